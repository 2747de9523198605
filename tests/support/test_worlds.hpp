#pragma once
// The built-in worlds (app/builtin_worlds.hpp), made once per test program;
// for tests that link intman_app.
#include "app/builtin_worlds.hpp"

namespace intman {

inline const WorldRegistry& TestWorlds() {
  static const WorldRegistry worlds = BuiltinWorlds();
  return worlds;
}

}  // namespace intman
