#pragma once
// Private: the Ipopt TNLP of problems (10) and (12) (docs/design.md §6.3) in the sparse
// multiple-shooting form with variables
//   x_0..x_N, v_0..v_N, u_0..u_{N-1}   (x_0, v_0 fixed by equal bounds),
// exact sparse Jacobian and exact sparse Hessian of the Lagrangian.
#include <IpTNLP.hpp>

#include <vector>

#include "intman/constraints.hpp"
#include "intman/trajectory_problem.hpp"

namespace intman::detail {

class TrajectoryTnlp : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  // `problem` must be valid and outlive this object.
  explicit TrajectoryTnlp(const TrajectoryProblem& problem);

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override;
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override;
  bool eval_f(Index n, const Number* x, bool new_x, Number& obj_value) override;
  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad_f) override;
  bool eval_g(Index n, const Number* x, bool new_x, Index m, Number* g) override;
  bool eval_jac_g(Index n, const Number* x, bool new_x, Index m, Index nele_jac, Index* iRow,
                  Index* jCol, Number* values) override;
  bool eval_h(Index n, const Number* x, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* iRow, Index* jCol,
              Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  // After the solve: the final iterate's controls u_0..u_{N-1}, and Ipopt's verdict.
  const std::vector<double>& controls() const { return controls_; }
  bool finalized() const { return finalized_; }

 private:
  enum class RowKind {
    kDynamicsX,  // x_{k+1} - x_k - h v_k - h^2 u_k / 2 = 0          (2)
    kDynamicsV,  // v_{k+1} - v_k - h u_k = 0                         (2)
    kPosition,   // x(t) <= upper: first inequality of (6), minimum wait of (12)
    kStopping,   // x(t) + v(t)^2 / (2|umin|) <= upper: second inequality of (6)
    kStopLine,   // v_k^2 + 2|umin| x_k <= upper: (9)
    kAffine,     // x_k + slope v_k <= upper at a node: one piece of x_k + D_h(v_k) in (9), (6)
  };
  struct Row {
    RowKind kind;
    PlanPoint point;     // the step (dynamics: k) and offset
    double upper = 0.0;  // right-hand side (already tightened by the margin)
    double slope = 0.0;  // kAffine only [s]
  };

  Index X(int k) const { return k; }
  Index V(int k) const { return n_steps_ + 1 + k; }
  Index U(int k) const { return 2 * n_steps_ + 2 + k; }
  int RowNonzeros(const Row& row) const;
  // x(t), v(t) of a plan point from the variables.
  double PointX(const Number* z, const PlanPoint& p) const;
  double PointV(const Number* z, const PlanPoint& p) const;
  double StepLength(int k) const;

  const TrajectoryProblem& problem_;
  int n_steps_ = 0;
  double brake_ = 0.0;  // |umin| [m/s^2]
  std::vector<Row> rows_;
  Index nnz_jac_ = 0;
  std::vector<double> controls_;
  bool finalized_ = false;
};

}  // namespace intman::detail
