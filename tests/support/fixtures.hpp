#pragma once
// Shared fixtures: the paper's geometry typed in from docs/design.md §2.4 (for unit tests
// that must not depend on the network loader), robots, and a plan checker.
#include "intman/geometry.hpp"
#include "intman/robot.hpp"

namespace intman::testing {

// The warehouse intersection of docs/design.md §2.4: 8 lanes, d = e = 7 m, w = 2.8 m
// (straight) or 2.475 m (turning), the conflict table of docs/design.md §2.4.
Geometry PaperGeometry();

// A robot with the paper's parameters (L = 0.75 m, ±2 m/s², vmax 1.5 m/s).
RobotParams PaperRobot(int id, int lane, double priority = 1.0, double vmax = 1.5);

}  // namespace intman::testing
