#include "chute/runfile/summary.hpp"
