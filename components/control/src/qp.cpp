#include "ddc/control/qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "checks.hpp"

namespace ddc::control {
namespace {

constexpr double kRhoMin = 1e-6;
constexpr double kRhoMax = 1e6;
constexpr double kEqualityRhoScale = 1e3;  // OSQP: equality rows get 1e3·ρ
constexpr double kTiny = 1e-30;

[[noreturn]] void qp_fail(const std::string& text) { throw QpError("qp: " + text); }

std::string value_text(double v) { return detail::format_value(v); }

double inf_norm(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>();
}

}  // namespace

void QpSettings::validate() const {
  const auto positive = [](const char* name, double v) {
    if (!std::isfinite(v) || v <= 0) qp_fail(std::string(name) + " = " + value_text(v) + ": must be > 0");
  };
  positive("rho", rho);
  positive("sigma", sigma);
  positive("eps_abs", eps_abs);
  positive("eps_primal_infeasible", eps_primal_infeasible);
  if (!std::isfinite(eps_rel) || eps_rel < 0) qp_fail("eps_rel = " + value_text(eps_rel) + ": must be >= 0");
  if (!(alpha > 0 && alpha < 2)) qp_fail("alpha = " + value_text(alpha) + ": must be in (0, 2)");
  if (max_iterations < 1) qp_fail("max_iterations = " + std::to_string(max_iterations) + ": must be >= 1");
  if (check_every < 1) qp_fail("check_every = " + std::to_string(check_every) + ": must be >= 1");
  if (adaptive_rho_every < 1) {
    qp_fail("adaptive_rho_every = " + std::to_string(adaptive_rho_every) + ": must be >= 1");
  }
  if (!(adaptive_rho_tolerance >= 1)) {
    qp_fail("adaptive_rho_tolerance = " + value_text(adaptive_rho_tolerance) + ": must be >= 1");
  }
}

std::string_view qp_status_name(QpStatus status) {
  switch (status) {
    case QpStatus::kSolved: return "solved";
    case QpStatus::kMaxIterations: return "max_iterations";
    case QpStatus::kPrimalInfeasible: return "primal_infeasible";
    case QpStatus::kNumericalError: return "numerical_error";
  }
  return "numerical_error";
}

DenseQp::DenseQp(const Eigen::MatrixXd& P, const Eigen::MatrixXd& A, const QpSettings& settings)
    : settings_(settings), P_(P), A_(A) {
  settings_.validate();
  const Eigen::Index n = P.rows();
  if (n == 0 || P.cols() != n) {
    qp_fail("P is " + std::to_string(P.rows()) + "x" + std::to_string(P.cols()) + ": must be square and non-empty");
  }
  if (A.cols() != n) {
    qp_fail("A has " + std::to_string(A.cols()) + " columns: must have " + std::to_string(n) + " (P's size)");
  }
  if (!P.allFinite()) qp_fail("P has a non-finite entry");
  if (!A.allFinite()) qp_fail("A has a non-finite entry");
  const double scale = std::max(1.0, P.cwiseAbs().maxCoeff());
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) qp_fail("P is not symmetric");
  P_ = 0.5 * (P + P.transpose());
  // Positive semi-definite: P + σI must admit a Cholesky factor (σ is the solver's own shift).
  Eigen::LLT<Eigen::MatrixXd> check(P_ + settings_.sigma * Eigen::MatrixXd::Identity(n, n));
  if (check.info() != Eigen::Success) qp_fail("P is not positive semi-definite");
  const Eigen::Index m = A.rows();
  At_ = A_.transpose();
  kkt_.resize(n, n);
  // llt_ gets its storage at the first factor() below (no LLT(n) temporary: Eigen 3.4's sized
  // constructor leaves its info field uninitialized, and moving it is undefined — UBSan).
  rho_vec_ = Eigen::VectorXd::Constant(m, settings_.rho);
  rho_inv_ = rho_vec_.cwiseInverse();
  equality_ = Eigen::VectorXd::Zero(m);
  for (Eigen::VectorXd* v : {&x_, &x_tilde_, &rhs_, &px_, &aty_}) v->setZero(n);
  for (Eigen::VectorXd* v : {&z_, &y_, &z_tilde_, &z_prev_, &y_prev_, &delta_y_, &ax_, &tmp_m_}) v->setZero(m);
  factor(settings_.rho);
}

void DenseQp::factor(double rho) {
  rho_ = rho;
  for (Eigen::Index i = 0; i < rho_vec_.size(); ++i) {
    rho_vec_[i] = equality_[i] > 0 ? kEqualityRhoScale * rho : rho;
    rho_inv_[i] = 1.0 / rho_vec_[i];
  }
  kkt_ = P_;
  kkt_.diagonal().array() += settings_.sigma;
  // A' diag(ρ) A, row by row of A: no temporaries.
  for (Eigen::Index i = 0; i < A_.rows(); ++i) {
    kkt_.noalias() += rho_vec_[i] * (A_.row(i).transpose() * A_.row(i));
  }
  llt_.compute(kkt_);
  if (llt_.info() != Eigen::Success) qp_fail("the KKT matrix P + sigma I + A' rho A is not positive definite");
}

void DenseQp::set_rho_vector(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  bool changed = false;
  for (Eigen::Index i = 0; i < l.size(); ++i) {
    const double eq = l[i] == u[i] ? 1.0 : 0.0;
    if (eq != equality_[i]) {
      equality_[i] = eq;
      changed = true;
    }
  }
  if (changed) factor(rho_);
}

void DenseQp::reset() {
  x_.setZero();
  z_.setZero();
  y_.setZero();
  factor(settings_.rho);
}

void DenseQp::warm_start(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (x.size() != x_.size() || y.size() != y_.size()) {
    qp_fail("warm start has sizes " + std::to_string(x.size()) + " and " + std::to_string(y.size()) +
            ": must be " + std::to_string(x_.size()) + " and " + std::to_string(y_.size()));
  }
  if (!x.allFinite() || !y.allFinite()) qp_fail("warm start has a non-finite entry");
  x_ = x;
  y_ = y;
  z_.noalias() = A_ * x_;
}

bool DenseQp::primal_infeasible(const Eigen::Ref<const Eigen::VectorXd>& l, const Eigen::Ref<const Eigen::VectorXd>& u) {
  const double norm = inf_norm(delta_y_);
  if (norm < kTiny) return false;
  const double eps = settings_.eps_primal_infeasible * norm;
  aty_.noalias() = At_ * delta_y_;
  if (inf_norm(aty_) > eps) return false;
  double support = 0;
  for (Eigen::Index i = 0; i < delta_y_.size(); ++i) {
    const double d = delta_y_[i];
    if (d > eps) {
      if (!std::isfinite(u[i])) return false;
      support += u[i] * d;
    } else if (d < -eps) {
      if (!std::isfinite(l[i])) return false;
      support += l[i] * d;
    }
  }
  return support < -eps;
}

QpResult DenseQp::solve(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& l,
                        const Eigen::Ref<const Eigen::VectorXd>& u) {
  const Eigen::Index n = x_.size();
  const Eigen::Index m = z_.size();
  if (q.size() != n) qp_fail("q has size " + std::to_string(q.size()) + ": must be " + std::to_string(n));
  if (l.size() != m || u.size() != m) {
    qp_fail("l and u have sizes " + std::to_string(l.size()) + " and " + std::to_string(u.size()) + ": must be " +
            std::to_string(m));
  }
  if (!q.allFinite()) qp_fail("q has a non-finite entry");
  for (Eigen::Index i = 0; i < m; ++i) {
    if (std::isnan(l[i]) || std::isnan(u[i]) || l[i] > u[i]) {
      qp_fail("bounds of row " + std::to_string(i) + " are [" + value_text(l[i]) + ", " + value_text(u[i]) +
              "]: need l <= u");
    }
  }
  set_rho_vector(l, u);
  const double alpha = settings_.alpha;
  const double sigma = settings_.sigma;
  QpResult result;
  result.status = QpStatus::kMaxIterations;
  // z from the warm start, projected: a bound change between solves keeps z feasible.
  z_ = z_.cwiseMax(l).cwiseMin(u);
  int iteration = 0;
  double primal = 0, dual = 0;
  while (iteration < settings_.max_iterations) {
    ++iteration;
    // x̃ = (P + σI + A'ρA)⁻¹ (σx − q + A'(ρz − y))
    tmp_m_ = rho_vec_.cwiseProduct(z_) - y_;
    rhs_.noalias() = At_ * tmp_m_;
    rhs_ += sigma * x_ - q;
    x_tilde_ = rhs_;
    llt_.solveInPlace(x_tilde_);
    z_tilde_.noalias() = A_ * x_tilde_;
    x_ = alpha * x_tilde_ + (1 - alpha) * x_;
    z_prev_ = z_;
    y_prev_ = y_;
    tmp_m_ = alpha * z_tilde_ + (1 - alpha) * z_prev_;  // relaxed z̃
    z_ = (tmp_m_ + rho_inv_.cwiseProduct(y_)).cwiseMax(l).cwiseMin(u);
    y_ += rho_vec_.cwiseProduct(tmp_m_ - z_);

    const bool last = iteration == settings_.max_iterations;
    if (iteration % settings_.check_every != 0 && !last) continue;
    if (!x_.allFinite() || !y_.allFinite()) {
      result.status = QpStatus::kNumericalError;
      break;
    }
    ax_.noalias() = A_ * x_;
    px_.noalias() = P_ * x_;
    aty_.noalias() = At_ * y_;
    tmp_m_ = ax_ - z_;
    primal = inf_norm(tmp_m_);
    rhs_ = px_ + q + aty_;
    dual = inf_norm(rhs_);
    const double primal_scale = std::max(inf_norm(ax_), inf_norm(z_));
    const double dual_scale = std::max({inf_norm(px_), inf_norm(aty_), inf_norm(q)});
    if (primal <= settings_.eps_abs + settings_.eps_rel * primal_scale &&
        dual <= settings_.eps_abs + settings_.eps_rel * dual_scale) {
      result.status = QpStatus::kSolved;
      break;
    }
    delta_y_ = y_ - y_prev_;
    if (primal_infeasible(l, u)) {
      result.status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (settings_.adaptive_rho && iteration % settings_.adaptive_rho_every == 0) {
      const double ratio = (primal / std::max(primal_scale, kTiny)) / std::max(dual / std::max(dual_scale, kTiny), kTiny);
      const double proposed = std::clamp(rho_ * std::sqrt(ratio), kRhoMin, kRhoMax);
      if (proposed > rho_ * settings_.adaptive_rho_tolerance || proposed < rho_ / settings_.adaptive_rho_tolerance) {
        factor(proposed);
      }
    }
  }
  if (result.status != QpStatus::kNumericalError) {
    ax_.noalias() = A_ * x_;
    px_.noalias() = P_ * x_;
    aty_.noalias() = At_ * y_;
    tmp_m_ = ax_ - z_;
    primal = inf_norm(tmp_m_);
    rhs_ = px_ + q + aty_;
    dual = inf_norm(rhs_);
  }
  result.iterations = iteration;
  result.primal_residual = primal;
  result.dual_residual = dual;
  result.objective = 0.5 * x_.dot(px_) + q.dot(x_);
  result.rho = rho_;
  return result;
}

}  // namespace ddc::control
