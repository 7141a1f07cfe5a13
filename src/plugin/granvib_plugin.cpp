// GRANVIB as a LAMMPS plugin: lammpsplugin_init() registers every GRANVIB style (the list is
// generated at configure time from the FixStyle/ComputeStyle/PairStyle macros, as for
// granvib_register()). Build: the project's CMake with -DGRANVIB_LAMMPS_BUILD=<LAMMPS build>;
// load: "plugin load granvibplugin.so", or its folder on LAMMPS_PLUGIN_PATH.
#include "lammpsplugin.h"
#include "version.h"

#include "lammps.h"

#include "granvib_style_compute.h"
#include "granvib_style_fix.h"
#include "granvib_style_pair.h"

using namespace LAMMPS_NS;

namespace {
template <typename T> void *fix_creator(void *lmp, int narg, char **arg)
{
  return new T(static_cast<LAMMPS *>(lmp), narg, arg);
}
template <typename T> void *compute_creator(void *lmp, int narg, char **arg)
{
  return new T(static_cast<LAMMPS *>(lmp), narg, arg);
}
template <typename T> void *pair_creator(void *lmp)
{
  return new T(static_cast<LAMMPS *>(lmp));
}
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto reg = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = LAMMPS_VERSION;
  plugin.author = "GRANVIB";
  plugin.handle = handle;
#define FIX_CLASS
#define FixStyle(key, Class)                                       \
  plugin.style = "fix";                                            \
  plugin.name = #key;                                              \
  plugin.info = "GRANVIB fix " #key;                               \
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_creator<Class>; \
  (*reg)(&plugin, lmp);
#include "granvib_style_fix.h"
#undef FixStyle
#undef FIX_CLASS
#define COMPUTE_CLASS
#define ComputeStyle(key, Class)                                        \
  plugin.style = "compute";                                             \
  plugin.name = #key;                                                   \
  plugin.info = "GRANVIB compute " #key;                                \
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_creator<Class>; \
  (*reg)(&plugin, lmp);
#include "granvib_style_compute.h"
#undef ComputeStyle
#undef COMPUTE_CLASS
#define PAIR_CLASS
#define PairStyle(key, Class)                                          \
  plugin.style = "pair";                                               \
  plugin.name = #key;                                                  \
  plugin.info = "GRANVIB pair " #key;                                  \
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_creator<Class>; \
  (*reg)(&plugin, lmp);
#include "granvib_style_pair.h"
#undef PairStyle
#undef PAIR_CLASS
}
