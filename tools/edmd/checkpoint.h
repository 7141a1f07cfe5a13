// GRANVIB EDMD: checkpoints: a binary, versioned image of the engine's state (everything a
// continued run needs; the calendar, the wall/base cache and the scan buffers are rebuilt), and
// the check that a loaded state is one the engine could have made.
#ifndef GRANVIB_EDMD_CHECKPOINT_H
#define GRANVIB_EDMD_CHECKPOINT_H

#include <string>

namespace granvib::edmd {

class Engine;

class Checkpoint {
public:
  // written to path + ".tmp", then renamed (a crash leaves the previous checkpoint)
  static void save(const Engine &e, const std::string &path);
  // throws std::runtime_error naming the file and what is wrong with it
  static Engine load(const std::string &path);

private:
  static void check(const Engine &e, const std::string &path);
};

}    // namespace granvib::edmd

#endif
