// lmp_granvib: Debian's LAMMPS with the GRANVIB styles registered before the input is read.
// Same command line as lmp; "-h" first lists the GRANVIB styles, then LAMMPS' own help.
#include "granvib_register.h"

#include "input.h"
#include "lammps.h"

#include <mpi.h>

#include <cstdio>
#include <cstring>

using namespace LAMMPS_NS;

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  bool help = false;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "-help")) help = true;
  if (help) {
    int me = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &me);
    if (me == 0) {
      std::printf("\nlmp_granvib: LAMMPS with the GRANVIB package (vibrofluidized granular beds)\n"
                  "GRANVIB styles:\n");
      const char *list = granvib_style_list();
      for (const char *p = list; *p;) {
        const char *e = std::strchr(p, '\n');
        std::printf("  %.*s\n", static_cast<int>(e - p), p);
        p = e + 1;
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  auto *lmp = new LAMMPS(argc, argv, MPI_COMM_WORLD);    // with -h: prints help and exits
  granvib_register(lmp);
  lmp->input->file();
  delete lmp;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
  return 0;
}
