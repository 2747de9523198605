#pragma once
// Trajectory problem instances as JSON lines, so that solves met in real
// streams can be saved, replayed and used to check one solver against another.
#include <string>

#include <nlohmann/json.hpp>

#include "intman/trajectory_problem.hpp"
#include "intman/trajectory_solver.hpp"

namespace intman {

nlohmann::json ProblemToJson(const TrajectoryProblem& problem);
// Throws InputError naming `source` and the field on malformed input.
TrajectoryProblem ProblemFromJson(const nlohmann::json& j, const std::string& source);
// One line: {"problem": ..., "status", "objective", "iterations", "solve_time_s", "message"}.
nlohmann::json SolveRecordToJson(const TrajectoryProblem& problem, const SolveResult& result);

}  // namespace intman
