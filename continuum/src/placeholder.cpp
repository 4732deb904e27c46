#include "chute/laws/closures.hpp"
