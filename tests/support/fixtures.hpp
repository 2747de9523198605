#pragma once
// Shared fixtures: the paper's geometry typed in from docs/design.md §2.4 (for unit tests
// that must not depend on the network loader), robots, and a plan checker.
#include "intman/geometry.hpp"
#include "intman/robot.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman::testing {

// The warehouse intersection of docs/design.md §2.4: 8 lanes, d = e = 7 m, w = 2.8 m
// (straight) or 2.475 m (turning), the conflict table of docs/design.md §2.4.
Geometry PaperGeometry();

// A robot with the paper's parameters (L = 0.75 m, ±2 m/s², vmax 1.5 m/s).
RobotParams PaperRobot(int id, int lane, double priority = 1.0, double vmax = 1.5);

// A coordinated problem (12) behind a leader that waits and then leaves, with
// a minimum wait inside a step and (6) at every 0.1 s, over [12, t_end] s;
// `shift` moves the start, leaving the problem's sizes alone.
TrajectoryProblem BehindAWaitingLeader(double h, double t_end = 72.0, double shift = 0.0);

}  // namespace intman::testing
