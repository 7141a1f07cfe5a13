// Compiled (syntax only) against each LAMMPS tree by tools/check_lammps_api.sh: the API that
// granvib_compat.h detects must be the one the tree has (EXPECT_NEW_API = 1 for add_request()).
#include "granvib_compat.h"

static_assert(LAMMPS_NS::granvib_compat::new_api == EXPECT_NEW_API,
              "granvib_compat.h detected the wrong neighbor-request API");
static_assert(LAMMPS_NS::granvib_compat::detail::has_comm_compute<LAMMPS_NS::Comm>::value ==
                  !EXPECT_NEW_API,
              "granvib_compat.h detected the wrong Comm API");
static_assert(LAMMPS_NS::granvib_compat::detail::has_get_by_id<LAMMPS_NS::Modify>::value ==
                  EXPECT_NEW_API,
              "granvib_compat.h detected the wrong Modify API");
