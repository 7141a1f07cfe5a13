// GRANVIB EDMD: output: summary.json (the resolved scene, the window, the ledger and its
// derived values, the run's speed) and the (r, z) and z profile CSVs.
#ifndef GRANVIB_EDMD_OUTPUT_H
#define GRANVIB_EDMD_OUTPUT_H

#include <cstdint>
#include <string>

namespace granvib::edmd {

class Engine;

// the version of the output contract these writers follow (python/granvib/output_contract.toml,
// [contract] version; a unit test compares the two)
constexpr int kContractVersion = 3;

// wall_seconds, events, collisions: the whole run's (all segments of a resumed run)
std::string summary_json(const Engine &e, double wall_seconds, uint64_t events,
                         uint64_t collisions);
// the (lateral, z) map (profiles_rz.csv or profiles_xz.csv: Boundary::map_file)
std::string profiles_map_csv(const Engine &e);
std::string profiles_z_csv(const Engine &e);
// the z profile of one [[species]] (profiles_z.<name>.csv: the contract's [profiles.species])
std::string species_z_csv(const Engine &e, int species);

}    // namespace granvib::edmd

#endif
