#pragma once
// grains::detail::StiffDamping: the implicit treatment of a stiff normal damping (Eq. 5 with the
// paper's gamma_n = 5e-4 s, ~1e4 contact times; docs/contacts.md "Stiff damping"). After each
// step's kicks (which carry the elastic and tangential forces only), one backward-Euler impulse
// per contact over the step:
//
//   M v' = M v* + dt J^T C u',   u' = -J v'   (u: the contacts' approach speeds; C: their normal
//                                              dashpots, c = gamma_n k_n at t + dt),
//
// which in the contacts' impulses lambda = c dt u' (> 0 pushing apart) is the convex quadratic
// program
//
//   minimise f(lambda) = 1/2 lambda^T H lambda - u*^T lambda,   H = J M^-1 J^T + (C dt)^-1,
//   subject to lambda >= -F_el dt where Eq. 5 is clamped (the normal force F_el + lambda/dt >= 0),
//
// u* = -J v* the approach speeds before the impulses, H symmetric positive definite. Five solvers,
// each giving the same bits for any thread count:
//
//  - gauss_seidel (the default with the clamp): projected Gauss-Seidel sweeps; for contact k of
//    approach speed u and impulse lambda, lambda_GS = (c dt u + b lambda) / (1 + b), b = c dt /
//    m_eff, 1/m_eff = H_kk - 1/(c dt), and lambda' = max(lower, lambda + omega (lambda_GS -
//    lambda)):
//    over-relaxed (omega = settings.relaxation) after settings.relaxation_from plain sweeps
//    (projected SOR converges for SPD H and 0 < omega < 2: Cryer, SIAM J. Control 9, 385 (1971)).
//    A plain first sweep is Shardlow's splitting for stiff pairwise dissipation (Shardlow, SIAM
//    J. Sci. Comput. 24, 1267 (2003)).
//  - accelerated_gradient: Nesterov's accelerated projected gradient (FISTA, Beck & Teboulle, SIAM
//    J. Imaging Sci. 2, 183 (2009); in contact dynamics Mazhar, Heyn, Negrut & Tasora, ACM Trans.
//    Graph. 34, 32 (2015)) with a diagonal (Jacobi) metric P = diag(1/H_kk), a backtracked step
//    1/L, and the gradient-based adaptive restart of O'Donoghue & Candes, Found. Comput. Math. 15,
//    715 (2015). In theory its iterations grow with the square root of the network's condition
//    number where plain Gauss-Seidel's grow with the condition number itself; in a settled bed it
//    takes fewer iterations than plain Gauss-Seidel but more than the over-relaxed sweeps, each
//    costing two products with H, so it is kept as the independent check (docs/contacts.md,
//    "Stiff damping").
//  - conjugate_gradient (Eq. 5 as printed only: no bounds, H lambda = u*): Jacobi-preconditioned
//    conjugate gradients (see conjugate_gradient()); fewer iterations than over-relaxed
//    Gauss-Seidel at about its time on one thread (docs/contacts.md, Cost).
//  - multilevel_conjugate_gradient (Eq. 5 as printed only): conjugate gradients preconditioned by
//    one V-cycle of smoothed-aggregation algebraic multigrid over the contact graph (Vanek, Mandel
//    & Brezina, Computing 56, 179 (1996); passes/stiff_multilevel.hpp) on H assembled explicitly:
//    contacts k and l sharing body b couple through
//      H_kl = sum_b s_kb s_lb (n_k . n_l / m_b + (r_kb x n_k) . I_b^-1 (r_lb x n_l)),
//    s_kb = +1 where b is the contact's body I, -1 where it is J, the product the matrix-free one
//    (apply, multiply_rows) makes. The hierarchy (aggregates, prolongators, coarse operators) is
//    built from one step's H and kept: each step the finest level takes the current H; with
//    StiffDampingSolver::multilevel_keep_coarse (the default) the coarse operators stay the
//    build's, also across changes of the contact graph (the rows' bodies, in order) until
//    multilevel_rebuild_fraction of the rows differ (prepare_hierarchy); without it they are the
//    Galerkin products of the current H through the kept prolongators, and any change of the graph
//    rebuilds (the cycle is SPD either way). On one thread; the matrix and graph the hierarchy was
//    built from are kept in checkpoints, so that a resumed run rebuilds the same hierarchy.
//  - gauss_seidel_conjugate_gradient (Eq. 5 as printed only; the default there through
//    StiffDampingSolver::Method::automatic): conjugate gradients preconditioned by symmetric
//    Gauss-Seidel in Gauss-Seidel's colour order, through Eisenstat's trick (see
//    gauss_seidel_conjugate_gradient()), its triangular solves on H's triangles assembled in
//    chunks of rows of one colour (assemble_triangles); fewer iterations and less time than the
//    others in the beds measured (docs/contacts.md, Cost).
//
// Conjugate gradients run on a team of threads with the bits of one thread: their products with H
// split by bodies (each body sums its contacts in list order) and by contacts, their dot products
// summed in fixed blocks of the list. Gauss-Seidel runs on one thread, sweeping the rows by colour
// (no two rows of a colour share a body; colour_rows()); the accelerated gradient on one thread.
//
// All start from the last step's impulses (a warm start: a creeping contact's barely changes) and
// stop when the impulse change a contact's own update would still make is at most `tolerance` x
// the largest of the impulses and elastic impulses F_el dt: for the two gradient methods the
// natural residual max_k |lambda_k - max(lower_k, lambda_k - P_k grad_k)| (zero exactly at the
// solution), for Gauss-Seidel the largest change of its last sweep. The velocities solved
// for are those the next drift moves with (v + F dt / 2m); the damping work counted is
// lambda (u_drift + u') / 2 per contact (see solve). Over-damped limit: with the elastic force F
// applied by the kicks, the fixed point of a contact is u = F / c at any dt (the creep velocity),
// where an exponential splitting would give 0.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <grains/concepts/neighbor_search.hpp>
#include <grains/concepts/rotation_integrator.hpp>
#include <grains/core/parallel.hpp>
#include <grains/core/simd.hpp>
#include <grains/passes/pass_declarations.hpp>
#include <grains/passes/stiff_damping_settings.hpp>
#include <grains/passes/stiff_multilevel.hpp>
#include <grains/state/body_arrays.hpp>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grains::detail {

/// A class template (of nothing) so that its members are compiled only in a scene whose law has
/// a stiff damping; detail::StiffDamping names it (passes/pass_declarations.hpp).
template <class>
class BasicStiffDamping {
 public:
  static constexpr std::uint32_t no_body = 0xffffffffu;
  /// The colours of Gauss-Seidel's order (colour_rows): one bit each in a body's mask.
  static constexpr std::size_t colours = 64;
  /// Rows per block of conjugate gradients' dot products (summed block by block in list order).
  static constexpr std::size_t block = 256;
  StiffDampingSolver settings;

  /// One contact of the solve: bodies I and J (J = no_body for a wall), the unit normal from J to
  /// I, the arms from the centres of mass to the contact point [m], the damping coefficient c
  /// [kg/s] and the elastic normal force F_el [N] at t + dt, and the impulse to start from [N s]
  /// (the last step's: a warm start; 0 for a new contact).
  struct Contact {
    std::uint32_t i, j;
    Eigen::Vector3d n, ri, rj;
    double c, elastic;
    double start = 0.0;
  };

  /// How the impulses are solved, refused naming the member unless 0 < tolerance < 1,
  /// max_iterations >= 1, 0 < relaxation < 2, and conjugate_gradient only where the law's kernel
  /// does not clamp Eq. 5 (Simulation::set_stiff_damping_solver).
  template <class Kernel>
  void configure(const StiffDampingSolver& s, const Kernel& kernel) {
    if (!(s.tolerance > 0.0 && s.tolerance < 1.0))
      throw std::invalid_argument(
          "grains: StiffDampingSolver::tolerance = " + std::to_string(s.tolerance) +
          " must lie in (0, 1): it is the largest impulse change, as a fraction of the "
          "network's largest impulse, at which a solve stops (default 1e-8)");
    if (s.max_iterations < 1)
      throw std::invalid_argument("grains: StiffDampingSolver::max_iterations must be at least 1");
    if (!(s.relaxation > 0.0 && s.relaxation < 2.0))
      throw std::invalid_argument(
          "grains: StiffDampingSolver::relaxation = " + std::to_string(s.relaxation) +
          " must lie in (0, 2), where over-relaxed Gauss-Seidel converges (default 1.7)");
    if (s.method != StiffDampingSolver::Method::accelerated_gradient &&
        s.method != StiffDampingSolver::Method::gauss_seidel &&
        s.method != StiffDampingSolver::Method::conjugate_gradient &&
        s.method != StiffDampingSolver::Method::multilevel_conjugate_gradient &&
        s.method != StiffDampingSolver::Method::gauss_seidel_conjugate_gradient &&
        s.method != StiffDampingSolver::Method::automatic)
      throw std::invalid_argument(
          "grains: StiffDampingSolver::method is none of accelerated_gradient, gauss_seidel, "
          "conjugate_gradient, multilevel_conjugate_gradient, gauss_seidel_conjugate_gradient "
          "and automatic");
    if (!(s.multilevel_rebuild_fraction >= 0.0 && s.multilevel_rebuild_fraction <= 1.0))
      throw std::invalid_argument(
          "grains: StiffDampingSolver::multilevel_rebuild_fraction = " +
          std::to_string(s.multilevel_rebuild_fraction) +
          " must lie in [0, 1]: it is the fraction of the contacts that may differ from those "
          "the multilevel hierarchy was built on before it is rebuilt (default 0.05)");
    if (kernel.implicit_damping()) check_method(s, kernel.clamps());
    settings = s;
  }

  /// What initialize() refuses where the kernel leaves its damping to the solve: a rotation
  /// scheme that takes no impulses (Rotation: the scene's scheme, or any other type for the
  /// isotropic path), and a method that cannot keep the clamp's bounds.
  template <class Rotation, class Kernel>
  void check_scene(const Kernel& kernel) const {
    if (!kernel.implicit_damping()) return;
    if constexpr (RotationIntegrator<Rotation> && !ImpulseAcceptingRotation<Rotation>)
      throw std::invalid_argument(
          "grains::Simulation::initialize: the contact law's stiff damping changes the "
          "bodies' angular velocities after each step, which the rotation scheme " +
          std::string(Rotation::name) +
          " cannot take (it has no "
          "add_angular_velocity and half_step_omega); use "
          "grains::ImplicitQuaternionLeapfrog (the default)");
    check_method(settings, kernel.clamps());
  }

  /// The implicit normal damping of the next step, at the end of this one (and at initialize(),
  /// `at_start`, for the first drift): the contacts of the last force evaluation (the contact
  /// pass's sphere pairs in list order, then the walls', where `walls` is not null), their
  /// dashpots at t + dt, one backward-Euler impulse each over a step on the velocities the next
  /// drift would move with (v + F dt / 2m, and the rotation scheme's half-step rate; `rotation`
  /// is the scheme, or any other type for the isotropic path), so that the bodies move at the
  /// over-damped creep speed F / c; the impulses added to the bodies' velocities now (the next
  /// half kick carries them into the drift), and the contact passes take the impulses and the
  /// work (take_impulses). wall_pair(I) is body I's material pair with the walls.
  template <class Contacts, class Walls, class Rotation, class WallPair>
  void after_step(Contacts& contacts, Walls* walls, BodyArrays& B, const SphereArrays& S,
                  std::span<const SpherePair> pairs, Rotation& rotation, WallPair&& wall_pair,
                  double dt, bool at_start, int threads, std::size_t min_per_thread) {
    clear();
    contacts.add_to_solve(*this, pairs, S, B, dt);
    if (walls) walls->add_to_solve(*this, S, B, contacts.kernel, wall_pair, dt);
    if (size() == 0) return;
    const double work =
        kick_bodies(B, rotation, dt, at_start, contacts.kernel.clamps(), threads, min_per_thread);
    contacts.take_impulses(*this, dt, work);
    if (walls) walls->take_impulses(*this, contacts.contacts, dt);
  }

  void clear() { contacts_.clear(); }
  void add(const Contact& k) { contacts_.push_back(k); }
  std::size_t size() const { return contacts_.size(); }

  /// Solves over the contacts added: v [body] world velocities, w [body] world angular
  /// velocities the next drift would move with (updated in place), v_drift, w_drift those of the
  /// drift that just ended, inverse masses and world inverse inertia tensors
  /// inv_inertia(body) = I_world^-1 (an Eigen::Matrix3d). Returns the damping work over the drift
  /// these velocities make [J] (>= 0). Throws std::runtime_error, naming the residual, when the
  /// solve has not converged in settings.max_iterations. Conjugate gradients run on up to
  /// `threads` threads, each with at least `min_per_thread` contacts (the result is the same).
  template <class InvInertia>
  double solve(std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3d>& w,
               const std::vector<Eigen::Vector3d>& v_drift,
               const std::vector<Eigen::Vector3d>& w_drift, const double* inv_mass,
               InvInertia&& inv_inertia, double dt, bool clamp, int threads = 1,
               std::size_t min_per_thread = 1) {
    check_method(settings, clamp);  // before any state changes
    // A contact without a dashpot (c = 0: a pair the touch test counts whose overlap rounds to
    // zero, where Hertz's stiffness and force vanish) takes no impulse, lambda = c dt u' = 0, and
    // stays out of the solve: its entry of H, 1/(c dt), would be infinite.
    solved_.clear();
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      const Contact& ct = contacts_[k];
      if (!(ct.c >= 0.0 && std::isfinite(ct.c) && std::isfinite(ct.elastic) &&
            std::isfinite(ct.start)))
        bad_contact(k);
      if (ct.c != 0.0) solved_.push_back(static_cast<std::uint32_t>(k));
    }
    impulse_.assign(contacts_.size(), 0.0);
    const std::size_t n = solved_.size();
    if (n == 0) return 0.0;
    gather_bodies(v.size(), v, w, inv_mass, inv_inertia);
    rows_.resize(n);
    double scale = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const Contact& ct = contacts_[solved_[k]];
      Row& r = rows_[k];
      r.i = local_[ct.i];
      r.j = ct.j == no_body ? no_body : local_[ct.j];
      r.n = ct.n;
      r.ai = ct.ri.cross(ct.n);
      r.wi = body_[r.i].inv_inertia * r.ai;
      double h = body_[r.i].inv_mass + r.ai.dot(r.wi);
      if (r.j != no_body) {
        r.aj = ct.rj.cross(ct.n);
        r.wj = body_[r.j].inv_inertia * r.aj;
        h += body_[r.j].inv_mass + r.aj.dot(r.wj);
      } else {
        r.aj.setZero();
        r.wj.setZero();
      }
      r.cdt = ct.c * dt;
      r.p = 1.0 / (h + 1.0 / r.cdt);
      const double b = r.cdt * h;  // c dt / m_eff
      r.gs_u = r.cdt / (1.0 + b);
      r.gs_lambda = b / (1.0 + b);
      r.lower = clamp ? -ct.elastic * dt : -HUGE_VAL;
      r.ustar = approach(r, body_v_, body_w_);
      scale = std::max(scale, ct.elastic * dt);
      // Warm start: the last step's impulse (a creeping contact's barely changes).
      lambda_[k] = std::max(ct.start, r.lower);
    }
    scale_ = scale;
    iterations_ = 0;
    applied_ = false;
    list_body_rows();
    using Method = StiffDampingSolver::Method;
    const Method method = settings.method != Method::automatic ? settings.method
                          : clamp                              ? Method::gauss_seidel
                                  : Method::gauss_seidel_conjugate_gradient;
    if (method == Method::gauss_seidel)
      gauss_seidel();
    else if (method == Method::conjugate_gradient)
      conjugate_gradient(parallel::team_for(threads, n, min_per_thread));
    else if (method == Method::multilevel_conjugate_gradient)
      multilevel_conjugate_gradient();
    else if (method == Method::gauss_seidel_conjugate_gradient)
      gauss_seidel_conjugate_gradient();
    else
      accelerated_gradient();
    // The velocities of the impulses found (body_v_, body_w_ now hold them), and those of the
    // drift that just ended (drift_v_, drift_w_), both in local order for the work below. The
    // bodies' dv, dw are apply(lambda_)'s already where the method's last act was the true
    // residual at the impulses it returns (true_residual).
    if (!applied_) apply(lambda_);
    drift_v_.resize(bodies_.size());
    drift_w_.resize(bodies_.size());
    for (std::size_t b = 0; b < bodies_.size(); ++b) {
      body_v_[b] += body_[b].dv;
      body_w_[b] += body_[b].dw;
      v[bodies_[b]] = body_v_[b];
      w[bodies_[b]] = body_w_[b];
      drift_v_[b] = v_drift[bodies_[b]];
      drift_w_[b] = w_drift[bodies_[b]];
    }
    for (std::uint32_t g : bodies_) local_[g] = no_body;
    ++report_.solves;
    report_.iterations += iterations_;
    report_.max_iterations = std::max(report_.max_iterations, iterations_);
    report_.last_iterations = iterations_;
    report_.last_contacts = n;
    report_.last_residual = residual_;
    // The damping work: the impulse against the mean of the approach speeds of the drift that
    // just ended and of the next one, lambda (u_drift + u') / 2 (the leapfrog's energy identity,
    // m (v' - v_drift) v_mean = F v_mean dt - lambda v_mean, with the kinetic energy at whole
    // steps taken at v_mean: an impact's first impulse removes 1/2 m* u^2, a creeping contact
    // loses F u dt).
    double work = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      work += lambda_[k] * 0.5 *
              (approach(rows_[k], drift_v_, drift_w_) + approach(rows_[k], body_v_, body_w_));
      impulse_[solved_[k]] = lambda_[k];
    }
    return work;
  }

  /// Refuses a method that cannot keep the clamp's bounds (the conjugate-gradient methods with
  /// the clamp).
  static void check_method(const StiffDampingSolver& s, bool clamp) {
    using Method = StiffDampingSolver::Method;
    const char* name =
        s.method == Method::conjugate_gradient                ? "conjugate_gradient"
        : s.method == Method::multilevel_conjugate_gradient   ? "multilevel_conjugate_gradient"
        : s.method == Method::gauss_seidel_conjugate_gradient ? "gauss_seidel_conjugate_gradient"
                                                              : nullptr;
    if (!clamp || name == nullptr) return;
    throw std::invalid_argument(
        std::string("grains: StiffDampingSolver::Method::") + name +
        " solves Eq. 5 as printed only (HertzMindlin::clamp_normal_force = false: no bounds on the "
        "impulses" +
        (s.method == Method::multilevel_conjugate_gradient
             ? "; no projected multilevel variant exists yet"
             : "") +
        "); with the clamp use gauss_seidel or accelerated_gradient");
  }

  /// multilevel_conjugate_gradient's assembled H over the last solve's rows (those with a
  /// dashpot, in list order), for tests and diagnostics.
  const SparseRows& system_matrix() const { return h_; }
  /// The hierarchy of the last multilevel solve.
  const SmoothedAggregation& hierarchy() const { return amg_; }
  /// hx = H x through the matrix-free product of the other methods, over the last solve's rows
  /// (for tests: the assembled H must agree with it).
  void system_product(const std::vector<double>& x, std::vector<double>& hx) { multiply(x, hx); }

  /// Contact k's impulse over the step [N s] after solve() (0 for a contact without a dashpot).
  double impulse(std::size_t k) const { return impulse_[k]; }
  /// Contact k's unit normal, from J to I.
  const Eigen::Vector3d& normal(std::size_t k) const { return contacts_[k].n; }
  const StiffDampingReport& report() const noexcept { return report_; }
  void reset_report() { report_ = {}; }

  template <class Archive>
  void checkpoint(Archive& a) {
    a.param("stiff_damping_method", settings.method,
            "the stiff damping's solver differs; set the same stiff_damping_solver()");
    a.param("stiff_damping_tolerance", settings.tolerance,
            "the stiff damping's tolerance differs; set the same stiff_damping_solver()");
    a.param("stiff_damping_relaxation", settings.relaxation,
            "the stiff damping's relaxation differs; set the same stiff_damping_solver()");
    a.param("stiff_damping_relaxation_from", settings.relaxation_from,
            "the stiff damping's relaxation_from differs; set the same stiff_damping_solver()");
    a.state("stiff_damping_step_scale", lipschitz_);
    // The report's fields of before the multilevel method, as one record (files written then
    // still load); the multilevel method's own state after it, only with that method.
    struct Saved {
      std::size_t solves, iterations, max_iterations, last_iterations, last_contacts;
      double last_residual;
    } saved{report_.solves,          report_.iterations,    report_.max_iterations,
            report_.last_iterations, report_.last_contacts, report_.last_residual};
    a.state("stiff_damping_report", saved);
    report_.solves = saved.solves;
    report_.iterations = saved.iterations;
    report_.max_iterations = saved.max_iterations;
    report_.last_iterations = saved.last_iterations;
    report_.last_contacts = saved.last_contacts;
    report_.last_residual = saved.last_residual;
    if (settings.method != StiffDampingSolver::Method::multilevel_conjugate_gradient) return;
    a.param("stiff_damping_multilevel_keep_coarse", settings.multilevel_keep_coarse,
            "the stiff damping's multilevel_keep_coarse differs; set the same "
            "stiff_damping_solver()");
    a.param("stiff_damping_multilevel_rebuild_fraction", settings.multilevel_rebuild_fraction,
            "the stiff damping's multilevel_rebuild_fraction differs; set the same "
            "stiff_damping_solver()");
    a.state("stiff_damping_multilevel_builds", report_.multilevel_builds);
    a.state("stiff_damping_multilevel_levels", report_.multilevel_levels);
    // Loaded, the hierarchy is rebuilt on the next solve from the matrix it was built from.
    a.state("stiff_damping_multilevel_graph", graph_);
    a.state("stiff_damping_multilevel_built_from", built_from_);
    if constexpr (requires { a.finished(); }) amg_.clear();
  }

 private:
  /// after_step's solve over the contacts added: the velocities the next drift would move with
  /// and those of the drift that just ended, the solve, and the velocity changes added to the
  /// bodies (bodies without a contact are left exactly as they were). Returns the damping work [J].
  template <class Rotation>
  double kick_bodies(BodyArrays& B, Rotation& rotation, double dt, bool at_start, bool clamp,
                     int threads, std::size_t min_per_thread) {
    const std::size_t nb = B.size();
    for (auto* v : {&kick_v_, &kick_v0_, &kick_w_, &kick_w0_, &kick_vd_, &kick_wd_}) v->resize(nb);
    auto inv_inertia = [&](std::uint32_t i) -> Eigen::Matrix3d {
      const Eigen::Matrix3d R = B.orientation(i).toRotationMatrix();
      return R * B.principal_moments(i).cwiseInverse().asDiagonal() * R.transpose();
    };
    const double h = 0.5 * dt;
    for (std::size_t i = 0; i < nb; ++i) {
      kick_v0_[i] = B.velocity(i) + (h * B.inv_mass[i]) * B.force(i);
      kick_v_[i] = kick_v0_[i];
      if constexpr (RotationIntegrator<Rotation>) {
        if constexpr (ImpulseAcceptingRotation<Rotation>)
          kick_w0_[i] = B.orientation(i) * rotation.half_step_omega(B, i);
      } else {
        kick_w0_[i] = B.omega_world(i) + (h / B.ix[i]) * B.torque(i);
      }
      kick_w_[i] = kick_w0_[i];
      // The drift that just ended moved with these (a full kick back; the rotation scheme's
      // gyroscopic change of the rate neglected there, in the energy count only); at the start,
      // where no drift was, the velocities themselves.
      const double back = at_start ? h : dt;
      kick_vd_[i] = kick_v_[i] - (back * B.inv_mass[i]) * B.force(i);
      const Eigen::Quaterniond q = B.orientation(i);
      kick_wd_[i] = kick_w0_[i] - back * (q * (B.principal_moments(i).cwiseInverse().asDiagonal() *
                                               (q.conjugate() * B.torque(i))));
    }
    // Conjugate gradients run on a team with at least min_per_thread contacts per thread (the
    // same bits for any team); the other solves on one thread.
    const double work = solve(kick_v_, kick_w_, kick_vd_, kick_wd_, B.inv_mass.data(), inv_inertia,
                              dt, clamp, threads, min_per_thread);
    for (std::size_t i = 0; i < nb; ++i) {
      const Eigen::Vector3d dv = kick_v_[i] - kick_v0_[i];
      if (!dv.isZero(0.0)) B.set_velocity(i, B.velocity(i) + dv);
      const Eigen::Vector3d dw = kick_w_[i] - kick_w0_[i];
      if (dw.isZero(0.0)) continue;
      const Eigen::Vector3d dwb = B.orientation(i).conjugate() * dw;
      if constexpr (RotationIntegrator<Rotation>) {
        if constexpr (ImpulseAcceptingRotation<Rotation>)
          rotation.add_angular_velocity(B, i, dwb.x(), dwb.y(), dwb.z());
      } else {
        B.set_omega_world(i, B.omega_world(i) + dw);
        B.set_omega_body(i, B.omega_body(i) + dwb);
      }
    }
    return work;
  }

  struct Row {
    Eigen::Vector3d n, ai, aj, wi, wj;  ///< the normal, r x n and I^-1 (r x n) of each body
    std::uint32_t i = 0, j = 0;         ///< the bodies' local indices (j = no_body: a wall)
    double cdt = 0.0;                   ///< c dt [kg]
    double p = 0.0;          ///< 1 / H_kk, H_kk = 1/m_eff + 1/(c dt) [kg] (the gradient's metric)
    double gs_u = 0.0;       ///< c dt / (1 + b), b = c dt / m_eff [kg] (Gauss-Seidel's update)
    double gs_lambda = 0.0;  ///< b / (1 + b) [1] (Gauss-Seidel's update)
    double lower = 0.0;      ///< the impulse's bound [N s]
    double ustar = 0.0;      ///< approach speed before the impulses [m/s]
  };
  /// What a sweep reads and writes of a body (dv, dw, the inverse mass) shares one cache line.
  struct alignas(64) Body {
    Eigen::Vector3d dv, dw;  ///< velocity changes of the impulses applied (apply)
    double inv_mass = 0.0;
    Eigen::Matrix3d inv_inertia;
  };

  /// Approach speed of row r with body velocities vv, ww (local indices) [m/s].
  static double approach(const Row& r, const std::vector<Eigen::Vector3d>& vv,
                         const std::vector<Eigen::Vector3d>& ww) {
    double s = r.n.dot(vv[r.i]) + r.ai.dot(ww[r.i]);
    if (r.j != no_body) s -= r.n.dot(vv[r.j]) + r.aj.dot(ww[r.j]);
    return -s;
  }

  /// The bodies the contacts touch, in order of first appearance, with their v*, w*, inverse mass
  /// and world inverse inertia.
  template <class InvInertia>
  void gather_bodies(std::size_t nb, const std::vector<Eigen::Vector3d>& v,
                     const std::vector<Eigen::Vector3d>& w, const double* inv_mass,
                     InvInertia& inv_inertia) {
    if (local_.size() < nb) local_.resize(nb, no_body);
    bodies_.clear();
    auto take = [&](std::uint32_t g) {
      if (g == no_body || local_[g] != no_body) return;
      local_[g] = static_cast<std::uint32_t>(bodies_.size());
      bodies_.push_back(g);
    };
    for (std::uint32_t k : solved_) {
      take(contacts_[k].i);
      take(contacts_[k].j);
    }
    const std::size_t m = bodies_.size();
    body_.resize(m);
    body_v_.resize(m);
    body_w_.resize(m);
    for (std::size_t b = 0; b < m; ++b) {
      const std::uint32_t g = bodies_[b];
      body_[b].inv_mass = inv_mass[g];
      body_[b].inv_inertia = inv_inertia(g);
      body_v_[b] = v[g];
      body_w_[b] = w[g];
    }
    lambda_.resize(solved_.size());
  }

  /// Each body's rows in list order (body_rows_[body_first_[b] ...], 2k for contact k's body I,
  /// 2k + 1 for its body J), so that a body sums its impulses on its own.
  void list_body_rows() {
    const std::size_t m = body_.size();
    body_first_.assign(m + 1, 0);
    for (const Row& r : rows_) {
      ++body_first_[r.i + 1];
      if (r.j != no_body) ++body_first_[r.j + 1];
    }
    for (std::size_t b = 0; b < m; ++b) body_first_[b + 1] += body_first_[b];
    body_rows_.resize(body_first_[m]);
    fill_.assign(body_first_.begin(), body_first_.end() - 1);
    for (std::size_t k = 0; k < rows_.size(); ++k) {
      const auto e = static_cast<std::uint32_t>(2 * k);
      body_rows_[fill_[rows_[k].i]++] = e;
      if (rows_[k].j != no_body) body_rows_[fill_[rows_[k].j]++] = e + 1;
    }
  }

  /// Bodies [first, last)'s velocity changes of impulses x (body_[b].dv, dw), each summing its
  /// rows in list order.
  void apply(const std::vector<double>& x, std::size_t first, std::size_t last) {
    for (std::size_t b = first; b < last; ++b) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero(),
                      l = Eigen::Vector3d::Zero();  // momentum, angular momentum
      for (std::uint32_t q = body_first_[b]; q < body_first_[b + 1]; ++q) {
        const std::uint32_t e = body_rows_[q];
        const Row& r = rows_[e >> 1];
        const double xk = x[e >> 1];
        if (e & 1u) {
          p -= xk * r.n;
          l -= xk * r.aj;
        } else {
          p += xk * r.n;
          l += xk * r.ai;
        }
      }
      body_[b].dv = body_[b].inv_mass * p;
      body_[b].dw = body_[b].inv_inertia * l;
    }
  }
  void apply(const std::vector<double>& x) { apply(x, 0, body_.size()); }

  /// hx = H x over rows [first, last) (the bodies' dv, dw already apply(x)'s).
  void multiply_rows(const std::vector<double>& x, std::vector<double>& hx, std::size_t first,
                     std::size_t last) const {
    for (std::size_t k = first; k < last; ++k) {
      const Row& r = rows_[k];
      double s = r.n.dot(body_[r.i].dv) + r.ai.dot(body_[r.i].dw);
      if (r.j != no_body) s -= r.n.dot(body_[r.j].dv) + r.aj.dot(body_[r.j].dw);
      hx[k] = s + x[k] / r.cdt;
    }
  }

  /// hx = H x.
  void multiply(const std::vector<double>& x, std::vector<double>& hx) {
    apply(x);
    hx.resize(rows_.size());
    multiply_rows(x, hx, 0, rows_.size());
  }

  /// The natural residual at x with gradient g = H x - u*, over the scale (and the scale updated
  /// with the impulses' own size).
  double residual(const std::vector<double>& x, const std::vector<double>& g) const {
    double worst = 0.0, scale = scale_;
    for (std::size_t k = 0; k < rows_.size(); ++k) {
      const Row& r = rows_[k];
      worst = std::max(worst, std::abs(x[k] - std::max(r.lower, x[k] - r.p * g[k])));
      scale = std::max(scale, std::abs(x[k]));
    }
    return scale > 0.0 ? worst / scale : 0.0;
  }

  /// A contact whose dashpot, elastic force or warm start is not finite (or the dashpot < 0):
  /// refused before the solve, which would carry it into every body it reaches.
  [[noreturn]] void bad_contact(std::size_t k) const {
    const Contact& ct = contacts_[k];
    std::ostringstream m;
    m << "grains: the stiff damping's contact " << k << " (bodies " << ct.i << " and ";
    if (ct.j == no_body)
      m << "a wall";
    else
      m << ct.j;
    m << ") has c = " << ct.c << " kg/s, F_el = " << ct.elastic << " N, a warm start of "
      << ct.start
      << " N s: the solve needs finite values and c >= 0; they came from the contact law (its "
         "overlap) or the "
         "last step's damping force";
    throw std::runtime_error(m.str());
  }

  [[noreturn]] void not_converged() const {
    std::ostringstream m;
    m << "grains: the stiff damping's solve did not converge in " << settings.max_iterations
      << " iterations over " << rows_.size() << " contacts (residual " << residual_
      << " of the largest impulse, tolerance " << settings.tolerance
      << "); raise StiffDampingSolver::max_iterations or tolerance "
         "(Simulation::stiff_damping_solver)";
    throw std::runtime_error(m.str());
  }

  void accelerated_gradient() {
    const std::size_t n = rows_.size();
    std::vector<double>& x = lambda_;
    multiply(x, hx_);
    grad_.resize(n);
    for (std::size_t k = 0; k < n; ++k) grad_[k] = hx_[k] - rows_[k].ustar;
    residual_ = residual(x, grad_);
    if (residual_ <= settings.tolerance) return;
    y_ = x;
    hy_ = hx_;
    gy_ = grad_;
    xn_.resize(n);
    // The step scale starts a little below the last solve's (the network changes slowly), at 1
    // at the least (the Jacobi metric makes H's diagonal 1, so L >= 1).
    double L = std::max(1.0, 0.9 * lipschitz_);
    double theta = 1.0;
    while (iterations_ < settings.max_iterations) {
      ++iterations_;
      double dhd = 0.0, dpd = 0.0;
      for (;;) {  // backtracking: L until the quadratic's curvature along the step is below it
        for (std::size_t k = 0; k < n; ++k)
          xn_[k] = std::max(rows_[k].lower, y_[k] - rows_[k].p * gy_[k] / L);
        multiply(xn_, hxn_);
        dhd = 0.0;
        dpd = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
          const double d = xn_[k] - y_[k];
          dhd += d * (hxn_[k] - hy_[k]);
          dpd += d * d / rows_[k].p;
        }
        if (!(dhd > L * dpd))
          break;  // (written so that a NaN, which finite inputs never make, cannot loop forever)
        L *= 2.0;
      }
      // Restart the momentum where the step turned against it (O'Donoghue & Candes).
      double turn = 0.0;
      for (std::size_t k = 0; k < n; ++k) turn += (y_[k] - xn_[k]) * (xn_[k] - x[k]) / rows_[k].p;
      if (turn > 0.0) theta = 1.0;
      const double theta_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * theta * theta));
      const double beta = (theta - 1.0) / theta_next;
      theta = theta_next;
      for (std::size_t k = 0; k < n; ++k) {
        grad_[k] = hxn_[k] - rows_[k].ustar;
        y_[k] = xn_[k] + beta * (xn_[k] - x[k]);
        hy_[k] = hxn_[k] + beta * (hxn_[k] - hx_[k]);
        gy_[k] = hy_[k] - rows_[k].ustar;
      }
      std::swap(x, xn_);
      std::swap(hx_, hxn_);
      residual_ = residual(x, grad_);
      if (residual_ <= settings.tolerance) break;
    }
    lipschitz_ = L;
    if (residual_ > settings.tolerance) not_converged();
  }

  /// Conjugate gradients preconditioned with the diagonal P = diag(1/H_kk) on H lambda = u* (the
  /// unclamped problem has no bounds: Hestenes & Stiefel, J. Res. Nat. Bur. Stand. 49, 409 (1952);
  /// Saad, Iterative Methods for Sparse Linear Systems, 2nd ed., SIAM 2003, Alg. 9.1), from the
  /// warm start, with the gradient g = H lambda - u* updated recursively and the gradient method's
  /// natural residual (unbounded: max_k |P_k g_k|, the change a contact's own update would make).
  /// The sums of a block of the list, and the largest values the residual takes (max is exact in
  /// any order; the sums are added block by block in list order, so a team gives one thread's
  /// bits).
  struct Partial {
    double sum = 0.0;    ///< the block's dot product
    double worst = 0.0;  ///< its largest |P_k g_k| [N s]
    double scale = 0.0;  ///< its largest |lambda_k| [N s]
  };
  /// The sum of `part`'s block sums in list order (every thread of a team alike).
  static double block_sum(const std::vector<Partial>& part) {
    double s = 0.0;
    for (const Partial& q : part) s += q.sum;
    return s;
  }
  /// The residual from `part`'s block maxima (conjugate gradients' natural residual, unbounded).
  double block_residual(const std::vector<Partial>& part) const {
    double worst = 0.0, scale = scale_;
    for (const Partial& q : part) {
      worst = std::max(worst, q.worst);
      scale = std::max(scale, q.scale);
    }
    return scale > 0.0 ? worst / scale : 0.0;
  }

  void conjugate_gradient(int team) {
    const std::size_t n = rows_.size();
    hx_.resize(n);
    grad_.resize(n);
    y_.resize(n);
    hy_.resize(n);
    const std::size_t blocks = (n + block - 1) / block;
    dot_.assign(blocks, Partial{});
    step_.assign(blocks, Partial{});
    std::atomic<bool> failed{false};
    team_.run(team, [&] {
      const auto t = static_cast<std::size_t>(parallel::seat.thread),
                 T = static_cast<std::size_t>(parallel::seat.team);
      const parallel::Share mine = parallel::share(n, block, t, T);
      const parallel::Share bodies = parallel::share(body_.size(), 8, t, T);
      std::size_t iterations = 0;
      double residual = conjugate_gradient_on_share(mine, bodies, iterations, failed);
      if (t == 0) {
        iterations_ = iterations;
        residual_ = residual;
      }
    });
    if (failed.load()) not_converged();
  }

  /// Conjugate gradients preconditioned with the diagonal P = diag(1/H_kk) on H lambda = u* (the
  /// unclamped problem has no bounds: Hestenes & Stiefel, J. Res. Nat. Bur. Stand. 49, 409 (1952);
  /// Saad, Iterative Methods for Sparse Linear Systems, 2nd ed., SIAM 2003, Alg. 9.1), from the
  /// warm start, with the gradient g = H lambda - u* updated recursively and the gradient method's
  /// natural residual (unbounded: max_k |P_k g_k|, the change a contact's own update would make).
  /// This thread's rows `mine` (whole blocks) and bodies; every thread takes the same decisions
  /// from the same block sums. Returns the residual; `failed` set where max_iterations ran out.
  double conjugate_gradient_on_share(parallel::Share mine, parallel::Share bodies,
                                     std::size_t& iterations, std::atomic<bool>& failed) {
    std::vector<double>& x = lambda_;
    std::vector<double>& g = grad_;
    std::vector<double>& d = y_;    // the search direction
    std::vector<double>& hd = hy_;  // H d
    // Rows [first, last) of this thread, block by block: f(k) for each, into that block's partial.
    const auto by_block = [&](std::vector<Partial>& part, auto&& f) {
      for (std::size_t b0 = mine.first; b0 < mine.last; b0 += block) {
        Partial q;
        for (std::size_t k = b0, e = std::min(b0 + block, mine.last); k < e; ++k) f(k, q);
        part[b0 / block] = q;
      }
    };
    apply(x, bodies.first, bodies.last);
    team_.sync();
    multiply_rows(x, hx_, mine.first, mine.last);
    by_block(step_, [&](std::size_t k, Partial& q) {
      g[k] = hx_[k] - rows_[k].ustar;
      d[k] = -rows_[k].p * g[k];
      q.sum -= g[k] * d[k];  // g^T P g
      q.worst = std::max(q.worst, std::abs(d[k]));
      q.scale = std::max(q.scale, std::abs(x[k]));
    });
    team_.sync();
    double gz = block_sum(step_);
    double residual = block_residual(step_);
    while (residual > settings.tolerance) {
      if (iterations >= settings.max_iterations) {
        failed.store(true);
        break;
      }
      ++iterations;
      apply(d, bodies.first, bodies.last);
      team_.sync();
      multiply_rows(d, hd, mine.first, mine.last);
      by_block(dot_, [&](std::size_t k, Partial& q) { q.sum += d[k] * hd[k]; });
      team_.sync();
      const double alpha = gz / block_sum(dot_);
      by_block(step_, [&](std::size_t k, Partial& q) {
        x[k] += alpha * d[k];
        g[k] += alpha * hd[k];
        const double pg = rows_[k].p * g[k];
        q.sum += g[k] * pg;
        q.worst = std::max(q.worst, std::abs(pg));
        q.scale = std::max(q.scale, std::abs(x[k]));
      });
      team_.sync();
      const double gz_next = block_sum(step_);
      residual = block_residual(step_);
      const double beta = gz_next / gz;
      gz = gz_next;
      for (std::size_t k = mine.first; k < mine.last; ++k) d[k] = beta * d[k] - rows_[k].p * g[k];
      team_.sync();
    }
    return residual;
  }

  /// The hierarchy for this solve's rows (the contact graph: each row's two global bodies, in
  /// order; graph_now_). Built from this step's H where none is kept for this graph; kept while
  /// the graph stays, the finest level taking this step's H and the coarse levels refreshed from
  /// it unless settings.multilevel_keep_coarse. With multilevel_keep_coarse it is also kept
  /// across changes of the graph while at most multilevel_rebuild_fraction of the rows differ
  /// from those it was built on (remap). After a checkpoint was loaded, it is first built again
  /// from the matrix it was built from (built_from_ on graph_), so that the run continues with
  /// the same hierarchy.
  void prepare_hierarchy() {
    const std::size_t n = rows_.size();
    contact_graph(graph_now_);
    if (graph_now_ != pattern_graph_ || h_.rows != n) {
      pattern_of(graph_now_, h_);
      scatter_map();
      pattern_graph_ = graph_now_;
    }
    assemble_values();
    if (amg_.empty() && !graph_.empty() && built_from_.size() > 0) {
      SparseRows built;
      pattern_of(graph_, built);
      if (built.nonzeros() == built_from_.size()) {
        built.val = built_from_;
        amg_.setup(built);
        amg_graph_ = graph_;
      }
    }
    if (!amg_.empty() && graph_now_ == amg_graph_) {
      amg_.refresh(h_, settings.multilevel_keep_coarse);
      return;
    }
    if (!amg_.empty() && settings.multilevel_keep_coarse && amg_.levels() > 1 && map_to_built()) {
      amg_.remap(h_, built_row_);
      amg_graph_ = graph_now_;
      return;
    }
    graph_ = graph_now_;
    amg_graph_ = graph_now_;
    built_from_ = h_.val;
    amg_.setup(h_);
    ++report_.multilevel_builds;
    report_.multilevel_levels = amg_.levels();
  }

  /// g[k]: row k's global bodies, I << 32 | J (J = no_body for a wall): the contact graph.
  void contact_graph(std::vector<std::uint64_t>& g) const {
    g.resize(rows_.size());
    for (std::size_t k = 0; k < rows_.size(); ++k) {
      const Row& r = rows_[k];
      const std::uint64_t j = r.j == no_body ? no_body : bodies_[r.j];
      g[k] = (std::uint64_t{bodies_[r.i]} << 32) | j;
    }
  }

  /// built_row_[k]: the row of graph_ that this solve's row k is (the same bodies, and the same
  /// rank among the rows of those bodies), SmoothedAggregation::no_row for a new one. False where
  /// more than settings.multilevel_rebuild_fraction of graph_'s rows differ (new plus ended).
  bool map_to_built() {
    auto ranked = [](const std::vector<std::uint64_t>& g,
                     std::vector<std::pair<std::uint64_t, std::uint32_t>>& out) {
      out.resize(g.size());
      for (std::size_t k = 0; k < g.size(); ++k) out[k] = {g[k], static_cast<std::uint32_t>(k)};
      std::sort(out.begin(), out.end());  // by bodies, then by row: equal keys in list order
    };
    ranked(graph_, built_sorted_);
    ranked(graph_now_, now_sorted_);
    built_row_.assign(graph_now_.size(), SmoothedAggregation::no_row);
    std::size_t a = 0, b = 0, matched = 0;
    while (a < built_sorted_.size() && b < now_sorted_.size()) {
      if (built_sorted_[a].first < now_sorted_[b].first) {
        ++a;
      } else if (now_sorted_[b].first < built_sorted_[a].first) {
        ++b;
      } else {
        built_row_[now_sorted_[b].second] = built_sorted_[a].second;
        ++matched;
        ++a;
        ++b;
      }
    }
    const double changed = static_cast<double>(graph_.size() - matched) +
                           static_cast<double>(graph_now_.size() - matched);
    return changed <= settings.multilevel_rebuild_fraction * static_cast<double>(graph_.size());
  }

  /// H's pattern for the rows of graph g (row k: itself and every row sharing a body with it,
  /// ascending), values 0.
  void pattern_of(const std::vector<std::uint64_t>& g, SparseRows& H) {
    const std::size_t n = g.size();
    ends_.clear();
    for (std::size_t k = 0; k < n; ++k) {
      const auto row = static_cast<std::uint32_t>(k);
      ends_.push_back({g[k] >> 32, row});
      if ((g[k] & 0xffffffffu) != no_body) ends_.push_back({g[k] & 0xffffffffu, row});
    }
    std::sort(ends_.begin(), ends_.end());  // each body's rows together, ascending
    // Each row's two runs of ends_ (its bodies').
    run_.assign(2 * n, {0, 0});
    for (std::size_t e = 0; e < ends_.size();) {
      std::size_t f = e;
      while (f < ends_.size() && ends_[f].first == ends_[e].first) ++f;
      for (std::size_t q = e; q < f; ++q) {
        const std::uint32_t k = ends_[q].second;
        auto& slot = ends_[e].first == (g[k] >> 32) ? run_[2 * k] : run_[2 * k + 1];
        slot = {static_cast<std::uint32_t>(e), static_cast<std::uint32_t>(f)};
      }
      e = f;
    }
    H = SparseRows{};
    H.rows = H.cols = n;
    H.first.assign(n + 1, 0);
    std::vector<std::uint32_t>& cols = cols_;  // scratch
    for (std::size_t k = 0; k < n; ++k) {
      cols.clear();
      for (const auto& [first, last] : {run_[2 * k], run_[2 * k + 1]})
        for (std::uint32_t q = first; q < last; ++q) cols.push_back(ends_[q].second);
      if (cols.empty()) cols.push_back(static_cast<std::uint32_t>(k));
      std::sort(cols.begin(), cols.end());
      cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
      H.col.insert(H.col.end(), cols.begin(), cols.end());
      H.first[k + 1] = static_cast<std::uint32_t>(H.col.size());
    }
    H.val.assign(H.col.size(), 0.0);
  }

  /// Where each body's pairs of rows add in h_ (h_pair_: for each body, for each pair q <= q' of
  /// its entries in body_rows_, the positions of (k, k') and (k', k)), and the diagonal's.
  void scatter_map() {
    auto at = [&](std::uint32_t k, std::uint32_t l) {
      const auto b = h_.col.begin() + h_.first[k], e = h_.col.begin() + h_.first[k + 1];
      return static_cast<std::uint32_t>(std::lower_bound(b, e, l) - h_.col.begin());
    };
    h_pair_.clear();
    for (std::size_t b = 0; b < body_.size(); ++b)
      for (std::uint32_t q = body_first_[b]; q < body_first_[b + 1]; ++q)
        for (std::uint32_t p = q; p < body_first_[b + 1]; ++p) {
          const std::uint32_t k = body_rows_[q] >> 1, l = body_rows_[p] >> 1;
          h_pair_.push_back(at(k, l));
          h_pair_.push_back(at(l, k));
        }
    h_diag_.resize(rows_.size());
    for (std::size_t k = 0; k < rows_.size(); ++k)
      h_diag_[k] = at(static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k));
  }

  /// H's values on the pattern: each body's pairs of entries in order, then 1/(c dt) on the
  /// diagonal (the same sums in the same order every time: the same bits on any thread count).
  void assemble_values() {
    std::fill(h_.val.begin(), h_.val.end(), 0.0);
    std::size_t t = 0;
    for (std::size_t b = 0; b < body_.size(); ++b)
      for (std::uint32_t q = body_first_[b]; q < body_first_[b + 1]; ++q) {
        const std::uint32_t e = body_rows_[q];
        const Row& r = rows_[e >> 1];
        const Eigen::Vector3d& a = e & 1u ? r.aj : r.ai;
        const double sign = e & 1u ? -1.0 : 1.0;
        for (std::uint32_t p = q; p < body_first_[b + 1]; ++p) {
          const std::uint32_t f = body_rows_[p];
          const Row& s = rows_[f >> 1];
          const Eigen::Vector3d& w = f & 1u ? s.wj : s.wi;
          const double h = (f & 1u ? -sign : sign) * (body_[b].inv_mass * r.n.dot(s.n) + a.dot(w));
          h_.val[h_pair_[t]] += h;
          if (h_pair_[t + 1] != h_pair_[t]) h_.val[h_pair_[t + 1]] += h;
          t += 2;
        }
      }
    for (std::size_t k = 0; k < rows_.size(); ++k) h_.val[h_diag_[k]] += 1.0 / rows_[k].cdt;
  }

  /// Conjugate gradients (Saad, Alg. 9.1) on H lambda = u* preconditioned by one V-cycle of the
  /// smoothed-aggregation hierarchy (prepare_hierarchy), from the warm start, on one thread; the
  /// residual and stopping rule as conjugate_gradient's (the natural residual max_k |g_k| / H_kk).
  void multilevel_conjugate_gradient() {
    const std::size_t n = rows_.size();
    prepare_hierarchy();
    std::vector<double>& x = lambda_;
    std::vector<double>& r = grad_;  // u* - H x
    std::vector<double>& d = y_;
    std::vector<double>& hd = hy_;
    std::vector<double>& z = xn_;
    hx_.resize(n);
    r.resize(n);
    d.resize(n);
    hd.resize(n);
    h_.multiply(x.data(), hx_.data());
    for (std::size_t k = 0; k < n; ++k) r[k] = rows_[k].ustar - hx_[k];
    auto natural = [&] {
      double worst = 0.0, scale = scale_;
      for (std::size_t k = 0; k < n; ++k) {
        worst = std::max(worst, std::abs(rows_[k].p * r[k]));
        scale = std::max(scale, std::abs(x[k]));
      }
      return scale > 0.0 ? worst / scale : 0.0;
    };
    residual_ = natural();
    if (residual_ <= settings.tolerance) return;
    amg_.apply(r, z);
    d = z;
    double rz = 0.0;
    for (std::size_t k = 0; k < n; ++k) rz += r[k] * z[k];
    while (true) {
      if (iterations_ >= settings.max_iterations) not_converged();
      ++iterations_;
      h_.multiply(d.data(), hd.data());
      double dhd = 0.0;
      for (std::size_t k = 0; k < n; ++k) dhd += d[k] * hd[k];
      const double alpha = rz / dhd;
      for (std::size_t k = 0; k < n; ++k) {
        x[k] += alpha * d[k];
        r[k] -= alpha * hd[k];
      }
      residual_ = natural();
      if (residual_ <= settings.tolerance) break;
      amg_.apply(r, z);
      double rz_next = 0.0;
      for (std::size_t k = 0; k < n; ++k) rz_next += r[k] * z[k];
      const double beta = rz_next / rz;
      rz = rz_next;
      for (std::size_t k = 0; k < n; ++k) d[k] = z[k] + beta * d[k];
    }
  }

  /// Gauss-Seidel's order: the rows by colour, no two rows of a colour sharing a body (greedy in
  /// list order: each row takes the lowest of the `colours` its two bodies are both free in), the
  /// colours in turn and list order within each; rows for which no colour is free (a body with
  /// that many rows) form a last group, visited in list order. order_[q] is the row visited q-th,
  /// group_first_[c] where colour c starts (group_first_[colours] the last group).
  void colour_rows() {
    const std::size_t n = rows_.size();
    triangles_graph_.clear();  // order_ changes: the triangles' pattern must be built again
    taken_.assign(body_.size(), 0);
    colour_.resize(n);
    group_first_.assign(colours + 2, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const Row& r = rows_[k];
      std::uint64_t busy = taken_[r.i];
      if (r.j != no_body) busy |= taken_[r.j];
      const std::size_t c =
          ~busy == 0 ? colours : static_cast<std::size_t>(std::countr_zero(~busy));
      if (c < colours) {
        taken_[r.i] |= std::uint64_t{1} << c;
        if (r.j != no_body) taken_[r.j] |= std::uint64_t{1} << c;
      }
      colour_[k] = static_cast<std::uint8_t>(c);
      ++group_first_[c + 1];
    }
    for (std::size_t c = 0; c <= colours; ++c) group_first_[c + 1] += group_first_[c];
    fill_.assign(group_first_.begin(), group_first_.end() - 1);
    order_.resize(n);
    for (std::size_t k = 0; k < n; ++k) order_[fill_[colour_[k]]++] = static_cast<std::uint32_t>(k);
  }

  /// Projected (over-relaxed) Gauss-Seidel, one thread, the rows in colour order (colour_rows):
  /// the rows of a colour share no body, so no update waits on the one before (on two threads,
  /// each colour split between them with a barrier after it was 1.5-1.8x slower than one thread:
  /// a barrier per colour and sweep, the partners' cache lines on the other core; docs/design.md).
  void gauss_seidel() {
    const std::size_t n = rows_.size();
    colour_rows();
    sweep_rows_.resize(n);
    sweep_lambda_.resize(n);
    for (std::size_t q = 0; q < n; ++q) {  // the rows in the order visited: each sweep streams them
      sweep_rows_[q] = rows_[order_[q]];
      sweep_lambda_[q] = lambda_[order_[q]];
    }
    apply(lambda_);
    for (Body& b : body_) {  // the velocities with the warm start's impulses
      b.dv += body_v_[&b - body_.data()];
      b.dw += body_w_[&b - body_.data()];
    }
    while (true) {
      ++iterations_;
      const double omega = iterations_ > settings.relaxation_from ? settings.relaxation : 1.0;
      double change = 0.0, scale = scale_;
      for (std::size_t q = 0; q < n; ++q) {
        const Row& r = sweep_rows_[q];
        double& x = sweep_lambda_[q];
        double s = r.n.dot(body_[r.i].dv) + r.ai.dot(body_[r.i].dw);
        if (r.j != no_body) s -= r.n.dot(body_[r.j].dv) + r.aj.dot(body_[r.j].dw);
        const double u = -s;                             // approach speed [m/s]
        const double gs = r.gs_u * u + r.gs_lambda * x;  // (c dt u + b lambda) / (1 + b)
        const double lambda = std::max(x + omega * (gs - x), r.lower);
        const double d = lambda - x;
        if (d != 0.0) {
          body_[r.i].dv += (d * body_[r.i].inv_mass) * r.n;
          body_[r.i].dw += d * r.wi;
          if (r.j != no_body) {
            body_[r.j].dv -= (d * body_[r.j].inv_mass) * r.n;
            body_[r.j].dw -= d * r.wj;
          }
        }
        x = lambda;
        change = std::max(change, std::abs(d));
        scale = std::max(scale, std::abs(lambda));
      }
      residual_ = scale > 0.0 ? change / scale : 0.0;
      if (residual_ <= settings.tolerance) break;
      if (iterations_ >= settings.max_iterations) not_converged();
    }
    for (std::size_t q = 0; q < n; ++q) lambda_[order_[q]] = sweep_lambda_[q];
  }

  /// The strict triangles of H = L + D + L^T in Gauss-Seidel's order (D = diag H), assembled for
  /// gauss_seidel_conjugate_gradient's triangular solves: row q (the row visited q-th) of L holds
  /// an entry for each row l visited before it and each body the two share,
  ///   H_ql (of body b) = s_qb s_lb (n_q . n_l / m_b + (r_qb x n_q) . I_b^-1 (r_lb x n_l)),
  /// (assemble_values' terms; a pair of rows sharing both bodies has an entry for each), its
  /// column the sweep position of l; L^T the same values transposed. The rows of a colour share
  /// no body, so no entry joins two of them and a triangular solve may take them in any order and
  /// together: the order is colour_rows' with each colour's rows sorted by their entries in L,
  /// then in L^T (most first), cut into chunks of up to `lanes` consecutive rows of one colour
  /// (each row of the last group, whose rows may be coupled, a chunk of its own), so that the
  /// rows of a chunk take about as many. The forward solve visits the chunks in order, the
  /// backward one in reverse; a triangle holds a chunk's entries slot by slot (slot s of its
  /// lane k at (first[c] + s) * lanes + k), an empty slot with column n and value 0.
  static constexpr std::size_t lanes = 8;
  struct Triangle {
    std::vector<std::uint32_t> first;  ///< [chunk + 1] its first slot (chunks in visiting order)
    std::vector<std::uint32_t> col;    ///< [slot * lanes + lane] sweep positions
    std::vector<double> val;           ///< H_ql [1/kg]
    std::vector<std::uint32_t> base;   ///< [sweep position] where its first entry is in col, val
  };
  /// The triangles' pattern for this solve's rows (colour_rows' order, and the place of each
  /// pair of rows sharing a body in both triangles, pair_slot_), kept while the contact graph is
  /// unchanged; then this step's values.
  void assemble_triangles() {
    const std::size_t n = rows_.size();
    contact_graph(graph_now_);
    if (graph_now_ != triangles_graph_) {
      colour_rows();
      triangles_pattern();
      triangles_graph_ = graph_now_;
    }
    // The values: each body's pairs of rows in pair_slot_'s order, the rows' terms of the body
    // gathered first.
    std::size_t t = 0;
    for (std::size_t b = 0; b < body_.size(); ++b) {
      const std::uint32_t f0 = body_first_[b], f1 = body_first_[b + 1];
      ends_n_.resize(f1 - f0);
      ends_a_.resize(f1 - f0);
      ends_w_.resize(f1 - f0);
      for (std::uint32_t f = f0; f < f1; ++f) {
        const std::uint32_t e = body_rows_[f];
        const Row& r = rows_[e >> 1];
        ends_n_[f - f0] = e & 1u ? -r.n : r.n;  // s_kb n_k
        ends_a_[f - f0] = e & 1u ? r.aj : r.ai;
        ends_w_[f - f0] = e & 1u ? -r.wj : r.wi;  // s_kb I_b^-1 (r_kb x n_k)
      }
      const double m = body_[b].inv_mass;
      for (std::uint32_t f = 0; f < f1 - f0; ++f) {
        const double sign = body_rows_[f0 + f] & 1u ? -1.0 : 1.0;
        for (std::uint32_t g = f + 1; g < f1 - f0; ++g, t += 2) {
          const double h = m * ends_n_[f].dot(ends_n_[g]) + sign * ends_a_[f].dot(ends_w_[g]);
          lower_.val[pair_slot_[t]] = h;
          upper_.val[pair_slot_[t + 1]] = h;
        }
      }
    }
    (void)n;
  }
  /// The pattern: colour_rows' order, each colour's rows sorted (a stable counting sort by their
  /// entries), the chunks (chunk_first_), both triangles' layout, and each pair's slots in both
  /// (pair_slot_), with their columns.
  void triangles_pattern() {
    const std::size_t n = rows_.size();
    auto place = [&] {
      position_.resize(n);
      for (std::size_t q = 0; q < n; ++q) position_[order_[q]] = static_cast<std::uint32_t>(q);
    };
    // Each row's entries in L and in L^T, by row (row_lo_, row_up_): they do not depend on the
    // order within the colours (no entry joins two rows of one colour), so the sorts below
    // leave them as they are.
    place();
    row_lo_.assign(n, 0);
    row_up_.assign(n, 0);
    std::size_t pairs = 0;
    for (std::size_t b = 0; b < body_.size(); ++b)
      for (std::uint32_t f = body_first_[b]; f < body_first_[b + 1]; ++f)
        for (std::uint32_t g = f + 1; g < body_first_[b + 1]; ++g, ++pairs) {
          const std::uint32_t k = body_rows_[f] >> 1, l = body_rows_[g] >> 1;
          const bool k_first = position_[k] < position_[l];
          ++row_lo_[k_first ? l : k];
          ++row_up_[k_first ? k : l];
        }
    chunk_first_.assign(1, 0);
    for (std::size_t c = 0; c < colours; ++c) {
      const std::uint32_t b = group_first_[c], e = group_first_[c + 1];
      if (b == e) continue;
      for (const auto* key : {&row_up_, &row_lo_}) {  // by L^T, then (stably) by L
        std::uint32_t most = 0;
        for (std::uint32_t q = b; q < e; ++q) most = std::max(most, (*key)[order_[q]]);
        bucket_.assign(most + 2, 0);
        for (std::uint32_t q = b; q < e; ++q) ++bucket_[most - (*key)[order_[q]] + 1];
        for (std::uint32_t k = 0; k <= most; ++k) bucket_[k + 1] += bucket_[k];
        members_.resize(e - b);
        for (std::uint32_t q = b; q < e; ++q)
          members_[bucket_[most - (*key)[order_[q]]]++] = order_[q];
        std::copy(members_.begin(), members_.end(), order_.begin() + b);
      }
      for (std::uint32_t q = b; q < e; q += lanes)
        chunk_first_.push_back(std::min<std::uint32_t>(q + lanes, e));
    }
    for (std::uint32_t q = group_first_[colours]; q < n; ++q) chunk_first_.push_back(q + 1);
    place();
    count_lo_.resize(n);  // the counts by sweep position
    count_up_.resize(n);
    for (std::size_t q = 0; q < n; ++q) {
      count_lo_[q] = row_lo_[order_[q]];
      count_up_[q] = row_up_[order_[q]];
    }
    layout(lower_, count_lo_, true);
    layout(upper_, count_up_, false);
    pair_slot_.resize(2 * pairs);
    count_lo_.assign(n, 0);  // now: the entries placed
    count_up_.assign(n, 0);
    std::size_t t = 0;
    for (std::size_t b = 0; b < body_.size(); ++b)
      for (std::uint32_t f = body_first_[b]; f < body_first_[b + 1]; ++f)
        for (std::uint32_t g = f + 1; g < body_first_[b + 1]; ++g, t += 2) {
          const std::uint32_t k = position_[body_rows_[f] >> 1], l = position_[body_rows_[g] >> 1];
          const std::uint32_t hi = std::max(k, l), lo = std::min(k, l);
          const std::uint32_t at_lo = lower_.base[hi] + lanes * count_lo_[hi]++;
          const std::uint32_t at_up = upper_.base[lo] + lanes * count_up_[lo]++;
          lower_.col[at_lo] = lo;
          upper_.col[at_up] = hi;
          pair_slot_[t] = at_lo;
          pair_slot_[t + 1] = at_up;
        }
  }
  /// T's slots for rows of `count` entries each, the chunks visited forward or backward; the
  /// columns n and the values 0 until filled.
  void layout(Triangle& T, const std::vector<std::uint32_t>& count, bool forward) {
    const std::size_t chunks = chunk_first_.size() - 1;
    T.first.assign(1, 0);
    T.base.resize(rows_.size());
    for (std::size_t u = 0; u < chunks; ++u) {
      const std::size_t c = forward ? u : chunks - 1 - u;
      std::uint32_t width = 0;
      for (std::uint32_t q = chunk_first_[c]; q < chunk_first_[c + 1]; ++q) {
        width = std::max(width, count[q]);
        T.base[q] = static_cast<std::uint32_t>(T.first.back() * lanes + (q - chunk_first_[c]));
      }
      T.first.push_back(T.first.back() + width);
    }
    T.col.assign(std::size_t{T.first.back()} * lanes, static_cast<std::uint32_t>(rows_.size()));
    T.val.assign(std::size_t{T.first.back()} * lanes, 0.0);
  }

  /// One triangular solve of the splitting H = L + D + L^T in Gauss-Seidel's order, D = 1/p:
  /// y = (D + L)^-1 v (T = lower_, forward) or (D + L^T)^-1 v (T = upper_, backward), v_q = v(q)
  /// and y indexed by sweep position (y with n + 1 entries, y[n] = 0 for the empty slots), each
  /// y_q also handed to put(q, y_q, k), k its lane in the chunk. v and put are templates on
  /// the value type W (double, or simd::Double for the `lanes` rows q, q + 1, ... of a chunk). A
  /// row reads only rows of the colours solved before its own.
  template <class V, class Put>
  void triangular_solve(const Triangle& T, bool forward, V&& v, std::vector<double>& y, Put&& put) {
    const std::size_t chunks = chunk_first_.size() - 1;
    const std::uint32_t* first = T.first.data();
    const std::uint32_t* col = T.col.data();
    const double* val = T.val.data();
    const double* p = sweep_p_.data();
    double* out = y.data();
    for (std::size_t u = 0; u < chunks; ++u) {
      const std::size_t c = forward ? u : chunks - 1 - u;
      const std::size_t q0 = chunk_first_[c], m = chunk_first_[c + 1] - q0;
      alignas(64) double s[lanes] = {};
      for (std::size_t e = first[u] * lanes; e < first[u + 1] * lanes; e += lanes)
        for (std::size_t k = 0; k < lanes; ++k) s[k] += val[e + k] * out[col[e + k]];
      // A whole chunk in one SIMD register where it holds `lanes` doubles, else lane by lane.
      auto finish = [&]<class W>(std::size_t k) {
        const std::size_t q = q0 + k;
        const W x = (v.template operator()<W>(q) - simd::load<W>(s + k)) * simd::load<W>(p + q);
        simd::store<W>(out + q, x);
        put.template operator()<W>(q, x, k);
      };
      if (m == lanes && simd::width<simd::Double> == lanes) {
        finish.template operator()<simd::Double>(0);
      } else {
        for (std::size_t k = 0; k < m; ++k) finish.template operator()<double>(k);
      }
    }
  }

  /// hx = H x in Gauss-Seidel's order from the assembled triangles, H = L + D + L^T with D =
  /// diag (x with n + 1 entries, x[n] = 0 for the empty slots): D x, then L x, then L^T x.
  void triangles_product(const std::vector<double>& x, const std::vector<double>& diag,
                         std::vector<double>& hx) const {
    const std::size_t n = rows_.size(), chunks = chunk_first_.size() - 1;
    hx.resize(n);
    for (std::size_t q = 0; q < n; ++q) hx[q] = diag[q] * x[q];
    for (const Triangle* T : {&lower_, &upper_}) {
      const std::uint32_t* first = T->first.data();
      const std::uint32_t* col = T->col.data();
      const double* val = T->val.data();
      for (std::size_t u = 0; u < chunks; ++u) {
        const std::size_t c = T == &lower_ ? u : chunks - 1 - u;
        const std::size_t q0 = chunk_first_[c], m = chunk_first_[c + 1] - q0;
        alignas(64) double s[lanes] = {};
        for (std::size_t e = first[u] * lanes; e < first[u + 1] * lanes; e += lanes)
          for (std::size_t k = 0; k < lanes; ++k) s[k] += val[e + k] * x[col[e + k]];
        for (std::size_t k = 0; k < m; ++k) hx[q0 + k] += s[k];
      }
    }
  }

  /// The natural residual of impulses x (in Gauss-Seidel's order) over the scale, from the true
  /// gradient H x - u* (the product in list order; lambda_ left holding x in list order).
  double true_residual(const std::vector<double>& x) {
    const std::size_t n = rows_.size();
    for (std::size_t q = 0; q < n; ++q) lambda_[order_[q]] = x[q];
    multiply(lambda_, hx_);
    applied_ = true;  // the bodies' dv, dw: apply(lambda_)
    double worst = 0.0, scale = scale_;
    for (std::size_t k = 0; k < n; ++k) {
      worst = std::max(worst, std::abs(rows_[k].p * (rows_[k].ustar - hx_[k])));
      scale = std::max(scale, std::abs(lambda_[k]));
    }
    return scale > 0.0 ? worst / scale : 0.0;
  }

  /// Conjugate gradients preconditioned by symmetric Gauss-Seidel, M = (D + L) D^-1 (D + L^T)
  /// in Gauss-Seidel's colour order, through Eisenstat's trick (Eisenstat, SIAM J. Sci. Stat.
  /// Comput. 2, 1 (1981); Saad, 2003, Sec. 9.2.2): conjugate gradients on the equivalent system
  /// B y = (D + L)^-1 u*, B = (D + L)^-1 H (D + L^T)^-1, preconditioned by D, lambda = (D +
  /// L^T)^-1 y. With H = (D + L) + (D + L^T) - D, a product B d is t + (D + L)^-1 (d - D t), t =
  /// (D + L^T)^-1 d: two triangular solves (each a pass over one triangle of H, assembled each
  /// step: assemble_triangles) and no product with H, where the preconditioned method written
  /// plainly would need two solves and a product. lambda is kept as
  /// the sum of the steps alpha t. The residual of the equivalent system, r~ = (D + L)^-1 (u* -
  /// H lambda), is recursive; the stopping rule is the other methods' natural residual of the
  /// true gradient (true_residual, through the matrix-free product: an independent check of the
  /// assembled triangles), evaluated once max_k |r~_k| (a row's forward-substituted
  /// change) has fallen below the tolerance. One thread.
  void gauss_seidel_conjugate_gradient() {
    const std::size_t n = rows_.size();
    assemble_triangles();  // (colour_rows where the graph changed)
    sweep_lambda_.resize(n + 1);
    sweep_lambda_[n] = 0.0;  // read by the triangles' empty slots (triangles_product)
    sweep_p_.resize(n);
    for (std::size_t q = 0; q < n; ++q) {
      sweep_p_[q] = rows_[order_[q]].p;
      sweep_lambda_[q] = lambda_[order_[q]];
    }
    std::vector<double>& x = sweep_lambda_;
    std::vector<double>& r = grad_;  // r~
    std::vector<double>& d = y_;
    std::vector<double>& t = hy_;
    std::vector<double>& w = xn_;
    std::vector<double>& z = hxn_;          // the forward solve's y
    std::vector<double>& g = gy_;           // scratch: the true residual, permuted
    std::vector<double>& diag = hx_sweep_;  // H_qq
    diag.resize(n);
    for (std::size_t q = 0; q < n; ++q) diag[q] = 1.0 / sweep_p_[q];
    // The warm start's gradient through the triangles (the splitting the iterations use); the
    // stopping rule's residual through the matrix-free product (true_residual).
    triangles_product(x, diag, g);
    {
      double worst = 0.0, scale = scale_;
      for (std::size_t q = 0; q < n; ++q) {
        g[q] = rows_[order_[q]].ustar - g[q];
        worst = std::max(worst, std::abs(sweep_p_[q] * g[q]));
        scale = std::max(scale, std::abs(x[q]));
      }
      residual_ = scale > 0.0 ? worst / scale : 0.0;
    }
    if (residual_ <= settings.tolerance) {  // confirmed by the stopping rule's own residual
      residual_ = true_residual(x);
      if (residual_ <= settings.tolerance) return;
    }
    for (auto* y : {&r, &t, &z}) y->assign(n + 1, 0.0);  // y[n] = 0: the chunks' empty slots
    triangular_solve(
        lower_, true, [&]<class W>(std::size_t q) { return simd::load<W>(g.data() + q); }, r,
        []<class W>(std::size_t, const W&, std::size_t) {});
    d.assign(n, 0.0);
    w.resize(n);
    double rz = 0.0, beta = 0.0;
    for (std::size_t q = 0; q < n; ++q) rz += r[q] * (r[q] * diag[q]);
    // Sums over the rows in `lanes` parts (row q's in part q % lanes, or its lane in a chunk),
    // added in order at the end: no chain of dependent additions through the rows.
    alignas(64) double worst[lanes], scale[lanes], part[lanes];
    while (true) {
      if (iterations_ >= settings.max_iterations) {
        residual_ = true_residual(x);
        not_converged();
      }
      ++iterations_;
      // The direction d = r D + beta d formed as the backward solve reaches each row (the first:
      // beta = 0, d = r D).
      triangular_solve(
          upper_, false,
          [&]<class W>(std::size_t q) {
            const W dq = simd::load<W>(r.data() + q) * simd::load<W>(diag.data() + q) +
                         beta * simd::load<W>(d.data() + q);
            simd::store<W>(d.data() + q, dq);
            return dq;
          },
          t,
          [&]<class W>(std::size_t q, const W& y, std::size_t) {
            simd::store<W>(w.data() + q,
                           simd::load<W>(d.data() + q) - simd::load<W>(diag.data() + q) * y);
          });
      // B d = t + (D + L)^-1 (d - D t)
      std::fill(part, part + lanes, 0.0);
      triangular_solve(
          lower_, true, [&]<class W>(std::size_t q) { return simd::load<W>(w.data() + q); }, z,
          [&]<class W>(std::size_t q, const W& y, std::size_t k) {
            const W gq = simd::load<W>(t.data() + q) + y;
            simd::store<W>(g.data() + q, gq);
            simd::store<W>(part + k, simd::load<W>(part + k) + simd::load<W>(d.data() + q) * gq);
          });
      double dbd = 0.0;
      for (std::size_t k = 0; k < lanes; ++k) dbd += part[k];
      const double alpha = rz / dbd;
      std::fill(worst, worst + lanes, 0.0);
      std::fill(scale, scale + lanes, scale_);
      std::fill(part, part + lanes, 0.0);
      std::size_t q = 0;
      auto step = [&](std::size_t q, std::size_t k) {
        x[q] += alpha * t[q];
        r[q] -= alpha * g[q];
        worst[k] = std::max(worst[k], std::abs(r[q]));
        scale[k] = std::max(scale[k], std::abs(x[q]));
        part[k] += r[q] * (r[q] * diag[q]);
      };
      for (; q + lanes <= n; q += lanes)
        for (std::size_t k = 0; k < lanes; ++k) step(q + k, k);
      for (; q < n; ++q) step(q, q % lanes);
      double most = 0.0, large = scale_, rz_next = 0.0;
      for (std::size_t k = 0; k < lanes; ++k) {
        most = std::max(most, worst[k]);
        large = std::max(large, scale[k]);
        rz_next += part[k];
      }
      if (!(large > 0.0) || most <= settings.tolerance * large) {
        residual_ = true_residual(x);
        if (residual_ <= settings.tolerance) return;
      }
      beta = rz_next / rz;
      rz = rz_next;
    }
  }

  /// [body] after_step's velocities: the next drift's (solved in place) and before the solve,
  /// the ended drift's, translational and angular.
  std::vector<Eigen::Vector3d> kick_v_, kick_v0_, kick_w_, kick_w0_, kick_vd_, kick_wd_;
  std::vector<Contact> contacts_;
  std::vector<std::uint32_t> solved_;  ///< [row] its contact (those with a dashpot, in list order)
  std::vector<double> impulse_;        ///< [contact] the last solve's impulse [N s]
  std::vector<Row> rows_;
  std::vector<Body> body_;
  std::vector<std::uint32_t> bodies_;  ///< [local] the global body
  std::vector<std::uint32_t> local_;   ///< [global body] its local index, no_body outside a solve
  std::vector<Eigen::Vector3d> body_v_, body_w_;    ///< [local] v*, w* (after a solve: its v', w')
  std::vector<Eigen::Vector3d> drift_v_, drift_w_;  ///< [local] the ended drift's v, w (the work)
  std::vector<double> lambda_, hx_, hxn_, grad_, y_, hy_, gy_, xn_;
  std::vector<std::uint32_t> body_first_, body_rows_,
      fill_;                                        ///< list_body_rows() (fill_ also colour_rows())
  std::vector<std::uint64_t> taken_;                ///< [local body] the colours its rows have
  std::vector<std::uint8_t> colour_;                ///< [row] its colour (colours: the last group)
  std::vector<std::uint32_t> group_first_, order_;  ///< colour_rows()
  std::vector<Row> sweep_rows_;                     ///< the rows in Gauss-Seidel's order
  Triangle lower_, upper_;                          ///< assemble_triangles()
  std::vector<std::uint32_t> position_;  ///< [row] its sweep position (assemble_triangles())
  /// [pair of rows sharing a body, in assemble_triangles' order] its slots in lower_, upper_
  std::vector<std::uint32_t> pair_slot_;
  std::vector<std::uint32_t> chunk_first_;      ///< [chunk + 1] its first sweep position
  std::vector<std::uint64_t> triangles_graph_;  ///< the contact graph the pattern is for
  std::vector<std::uint32_t> count_lo_, count_up_, row_lo_, row_up_, bucket_, members_,
      cols_;                                               ///< scratch
  std::vector<Eigen::Vector3d> ends_n_, ends_a_, ends_w_;  ///< assemble_triangles()' scratch
  std::vector<double> sweep_p_;                            ///< [sweep position] p = 1 / H_qq
  std::vector<double> sweep_lambda_;                       ///< their impulses during the sweeps
  std::vector<double> hx_sweep_;  ///< gauss_seidel_conjugate_gradient: H_qq in sweep order
  std::vector<Partial> dot_,
      step_;  ///< conjugate gradients' block sums: d^T H d; g^T P g and the residual
  parallel::Team team_;
  SmoothedAggregation amg_;                     ///< multilevel_conjugate_gradient's hierarchy
  SparseRows h_;                                ///< its assembled H (this step's values)
  std::vector<std::uint32_t> h_pair_, h_diag_;  ///< scatter_map()
  /// [row] global bodies (I << 32 | J) of the rows the hierarchy was built on (graph_), of this
  /// solve's (graph_now_), of h_'s pattern, of the hierarchy's finest level now (after remaps).
  std::vector<std::uint64_t> graph_, graph_now_, pattern_graph_, amg_graph_;
  std::vector<double> built_from_;        ///< the H values the hierarchy was built from (on graph_)
  std::vector<std::uint32_t> built_row_;  ///< map_to_built()
  std::vector<std::pair<std::uint64_t, std::uint32_t>> built_sorted_, now_sorted_,
      ends_;                                                  ///< scratch
  std::vector<std::pair<std::uint32_t, std::uint32_t>> run_;  ///< pattern_of()'s scratch
  double scale_ = 0.0;
  double residual_ = 0.0;
  /// The bodies' dv, dw are apply(lambda_)'s (set by true_residual, cleared at each solve's start;
  /// nothing else changes lambda_ or dv, dw after it in gauss_seidel_conjugate_gradient).
  bool applied_ = false;
  double lipschitz_ = 1.0;  ///< the last solve's step scale L (the next one starts from it)
  std::size_t iterations_ = 0;
  StiffDampingReport report_;
};

}  // namespace grains::detail
