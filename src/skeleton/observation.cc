#include "skeleton/observation.h"

namespace plcr {

int Observation::NumObserved() const { return static_cast<int>((weights.array() > 0).count()); }

}  // namespace plcr
