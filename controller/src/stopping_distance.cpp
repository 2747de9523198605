#include "intman/stopping_distance.hpp"

#include <algorithm>
#include <cmath>

namespace intman {

double GridStoppingDistance(double v, double h, double umin_mps2) {
  const double b = -umin_mps2;
  if (v <= 0) return 0.0;
  const double m = std::floor(v / (b * h));
  const double r = v - m * b * h;
  return (v * v - r * r) / (2 * b) + r * h / 2;
}

std::vector<AffinePiece> GridStoppingPieces(double vmax, double h, double umin_mps2) {
  std::vector<AffinePiece> pieces;
  GridStoppingPieces(vmax, h, umin_mps2, pieces);
  return pieces;
}

void GridStoppingPieces(double vmax, double h, double umin_mps2, std::vector<AffinePiece>& pieces) {
  // On [m b h, (m+1) b h]: D_h(v) = (m + 1/2) h v - m (m + 1) b h^2 / 2.
  const double b = -umin_mps2;
  pieces.clear();
  for (int m = 0;; ++m) {
    const double md = m;
    pieces.push_back({(md + 0.5) * h, -md * (md + 1) * b * h * h / 2});
    if ((md + 1) * b * h >= vmax) break;
  }
}

Trajectory GridBrakingPlan(const std::vector<double>& node_times, RobotState start,
                           double umin_mps2) {
  std::vector<double> u;
  GridBrakingControls(node_times, start, umin_mps2, u);
  return Trajectory::FromControls(node_times, start, std::move(u));
}

void GridBrakingControls(const std::vector<double>& node_times, RobotState start, double umin_mps2,
                         std::vector<double>& u) {
  u.resize(node_times.size() - 1);
  double v = start.v;
  for (size_t k = 0; k < u.size(); ++k) {
    const double h = node_times[k + 1] - node_times[k];
    u[k] = std::max(umin_mps2, -v / h);
    v += h * u[k];
  }
}

double GridBrakingDistance(double v, const std::vector<double>& first_steps, double h,
                           double umin_mps2) {
  double distance = 0.0;
  for (double hk : first_steps) {
    if (v <= 0) return distance;
    const double u = std::max(umin_mps2, -v / hk);
    distance += v * hk + 0.5 * u * hk * hk;
    v += u * hk;
  }
  return distance + GridStoppingDistance(v, h, umin_mps2);
}

}  // namespace intman
