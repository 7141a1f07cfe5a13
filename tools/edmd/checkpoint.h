// GRANVIB EDMD: checkpoints: a binary, versioned image of the engine's state (everything a
// continued run needs; the calendar, the wall/base cache and the scan buffers are rebuilt), and
// the check that a loaded state is one the engine could have made.
//
// The file: the magic GVEDMDCK, the format version, the resolved scene (TOML), the fields
// Engine::fields lists (with Tally::fields), the magic again. One list of fields serves the
// writer and the reader (Engine::save and Engine::load, checkpoint.cpp): a field added to the
// list is saved and loaded, and the format's version is raised with every change of the list
// or of a record's layout (older files are refused by name).
#ifndef GRANVIB_EDMD_CHECKPOINT_H
#define GRANVIB_EDMD_CHECKPOINT_H

#include <cstdint>

namespace granvib::edmd {

constexpr uint32_t kCheckpointVersion = 20;

}    // namespace granvib::edmd

#endif
