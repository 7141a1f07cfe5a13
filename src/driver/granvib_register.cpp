// Registers every GRANVIB style with a running LAMMPS instance, as LAMMPS' PLUGIN package does:
// Modify's public fix_map / compute_map (and Force's pair_map) take creator functions.
// The list of styles is generated at configure time from the FixStyle/ComputeStyle macros.
#include "granvib_register.h"

#include "force.h"
#include "lammps.h"
#include "modify.h"

#include <string>
#include <vector>

#include "granvib_style_compute.h"
#include "granvib_style_fix.h"
#include "granvib_style_pair.h"

using namespace LAMMPS_NS;

namespace {
template <typename T> Fix *fix_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}
template <typename T> Compute *compute_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new T(lmp, narg, arg);
}
template <typename T> Pair *pair_creator(LAMMPS *lmp)
{
  return new T(lmp);
}

struct Entry {
  const char *kind;
  const char *name;
};

std::vector<Entry> &registry()
{
  static std::vector<Entry> list;
  return list;
}

// Visit every style: fn(kind, name, install) where install(lmp) adds it to the maps.
int install_all(LAMMPS *lmp)
{
  int n = 0;
  registry().clear();
#define FIX_CLASS
#define FixStyle(key, Class)                                               \
  if (lmp) (*lmp->modify->fix_map)[#key] = &fix_creator<Class>;            \
  registry().push_back({"fix", #key});                                     \
  ++n;
#include "granvib_style_fix.h"
#undef FixStyle
#undef FIX_CLASS
#define COMPUTE_CLASS
#define ComputeStyle(key, Class)                                           \
  if (lmp) (*lmp->modify->compute_map)[#key] = &compute_creator<Class>;    \
  registry().push_back({"compute", #key});                                 \
  ++n;
#include "granvib_style_compute.h"
#undef ComputeStyle
#undef COMPUTE_CLASS
#define PAIR_CLASS
#define PairStyle(key, Class)                                              \
  if (lmp) (*lmp->force->pair_map)[#key] = &pair_creator<Class>;           \
  registry().push_back({"pair", #key});                                    \
  ++n;
#include "granvib_style_pair.h"
#undef PairStyle
#undef PAIR_CLASS
  return n;
}
}    // namespace

extern "C" int granvib_register(void *lmp)
{
  return install_all(static_cast<LAMMPS *>(lmp));
}

extern "C" const char *granvib_style_list()
{
  static std::string text;
  install_all(nullptr);
  text.clear();
  for (const auto &e : registry()) text += std::string(e.kind) + " " + e.name + "\n";
  return text.c_str();
}
