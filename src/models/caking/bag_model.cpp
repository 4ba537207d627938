// SPDX-License-Identifier: BSD-3-Clause
// Time step of the coupled bag model (see bag_model.hpp for the equations and the scheme).
#include "models/caking/bag_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace granflow::caking {

namespace {

enum : int { ModeOff = 0, ModeCondensing = 1, ModeDriedOut = 2 };
// Per-cell state of the lower positivity bound within a step: the tangent is below it (a
// candidate), and the bound is applied (the tangent solve took X below zero in this cell).
enum : int { LimitCandidate = 1, LimitApplied = 2 };

ScalarField field(const std::string& name, Index n) { return ScalarField("granflow::bag::" + name, n); }

// Linearised implicit exchange coefficients. mdot = (ga + gc) rho_v^{n+1} + (sa + sc) per volume,
// with X^{n+1} eliminated from the backward-Euler sorption law, and the vapour row
//   V (eps/dt + ga + gc) rho_v - fluxes = V (eps rho_v^n/dt - sa - sc).
template <class Exec>
void exchange_coefficients(const Exec& exec, Index n, const MoistureProps& mp, Real dt, const ConstScalarField& vol,
                           const ConstScalarField& eps, const ConstScalarField& rhob, const ConstScalarField& T_m,
                           const ConstScalarField& rv_star, const ConstScalarField& rv_old,
                           const ConstScalarField& X_old, const ConstScalarField& W_old, const ConstIndexView& mode,
                           const IndexView& limit, const ScalarField& ga, const ScalarField& sa, const ScalarField& gc, const ScalarField& sc,
                           const ScalarField& cap, const ScalarField& rhs) {
  const GabIsotherm iso = mp.isotherm;
  const Real km = mp.sorption_rate, hc = mp.condensation_rate, ac = mp.deliquescence_activity;
  Kokkos::parallel_for(
      GF_LABEL("bag::exchange_coefficients"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
        const Real e = eps(i), rb = rhob(i), v = vol(i);
        if (!(e > 0 && rb > 0)) {
          ga(i) = sa(i) = gc(i) = sc(i) = 0;
          cap(i) = v / dt;
          rhs(i) = 0;
          return;
        }
        const Real tm = T_m(i);
        const Real rs = saturation_vapour_density(tm);
        // Linearisation point. The isotherm holds for K a < 1 only; an iterate beyond saturation
        // (possible within a large step's Picard pass, before the active set has caught up with the
        // new temperature) is linearised at a = min(1, 0.99/K) instead, on the valid branch.
        const Real a_max = math::min(1.0, 0.99 / iso.k_of(tm));
        const Real a = math::min(rv_star(i) / rs, a_max);
        const Real rstar = a < a_max ? rv_star(i) : a_max * rs;
        const Real xe = iso.x_eq(a, tm);
        const Real f = rb * km / (1.0 + km * dt);
        Real s = iso.dx_da(a, tm) / rs;  // dX_eq/d rho_v: the tangent (Newton) linearisation
        Real e0 = xe - s * rstar;
        // Positivity limiter on the linearised isotherm X_lin = e0 + s rho_v. With it,
        //   X^{n+1} = (X^n + k_m dt X_lin(rho_v^{n+1})) / (1 + k_m dt).
        // (1) rho_v^{n+1} >= 0: the vapour matrix is an M-matrix, so a non-negative right-hand side
        //     suffices, i.e. the uptake at rho_v = 0 must not exceed what the vapour holds:
        //     f (e0 - X^n) <= eps rho_v^n / dt (the condensation terms only add to the rhs). Always
        //     applied (the bound lies far from the tangent unless the vapour would be emptied).
        // (2) X^{n+1} >= X^n / (2 (1 + k_m dt)) > 0 for every rho_v >= 0 needs e0 >= -X^n/(2 k_m dt).
        //     On the convex (multilayer) branch the tangent's intercept is negative, and at a large
        //     k_m dt a cell that loses vapour would take X below zero along the tangent. This bound
        //     would also flatten lines that do no harm (a less accurate, non-Newton linearisation),
        //     so it is applied only in cells where the tangent solve did take X below zero (the
        //     active-set loop flags them and re-solves; see update_condensation_modes).
        // Where a bound applies, e0 is clamped to it and the slope is taken so the line still passes
        // through the linearisation point (rho_v*, X_eq(rho_v*)), a chord with s > 0. The converged
        // Picard fixed point (rho_v = rho_v*) is therefore the nonlinear isotherm's, as without the
        // limiter; at the default steps neither bound acts and nothing changes.
        if (rstar > 0) {
          const Real lo = -0.5 * X_old(i) / (km * dt);
          const Real hi = X_old(i) + e * rv_old(i) / (dt * f);
          Real e0c = e0 > hi ? hi : e0;
          if (e0c < lo) {
            if (limit(i) & LimitApplied)
              e0c = lo;
            else
              limit(i) |= LimitCandidate;
          }
          if (e0c != e0) {
            e0 = e0c;
            s = (xe - e0) / rstar;
          }
        }
        ga(i) = f * s;
        sa(i) = f * (e0 - X_old(i));
        const int m = mode(i);
        if (m == ModeCondensing) {
          gc(i) = e * hc;
          sc(i) = -e * hc * ac * rs;
        } else if (m == ModeDriedOut) {
          gc(i) = 0;
          sc(i) = -rb * W_old(i) / dt;
        } else {
          gc(i) = 0;
          sc(i) = 0;
        }
        cap(i) = v * (e / dt + ga(i) + gc(i));
        rhs(i) = v * (e * rv_old(i) / dt - sa(i) - sc(i));
      });
}

// Active-set update for the bridge liquid; returns how many cells changed mode.
// Also flags for the lower positivity bound the candidate cells whose X the solve took below zero.
template <class Exec>
Index update_condensation_modes(const Exec& exec, Index n, const MoistureProps& mp, Real dt, const ConstScalarField& eps,
                                const ConstScalarField& rhob, const ConstScalarField& T_m, const ConstScalarField& rv,
                                const ConstScalarField& X_old, const ConstScalarField& W_old,
                                const ConstScalarField& ga, const ConstScalarField& sa, const ConstScalarField& gc,
                                const ConstScalarField& sc, const IndexView& mode, const IndexView& limit) {
  const Real ac = mp.deliquescence_activity;
  Index changes = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::condensation_modes"), Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i, Index & acc) {
        if (!(eps(i) > 0 && rhob(i) > 0)) return;
        if (limit(i) == LimitCandidate && X_old(i) + dt * (ga(i) * rv(i) + sa(i)) / rhob(i) < 0) {
          limit(i) = LimitApplied;
          ++acc;
        }
        const int m = mode(i);
        if (m == ModeOff) {
          if (rv(i) > ac * saturation_vapour_density(T_m(i)) * (1.0 + 1e-12)) {
            mode(i) = ModeCondensing;
            ++acc;
          }
        } else if (m == ModeCondensing) {
          const Real w = W_old(i) + dt * (gc(i) * rv(i) + sc(i)) / rhob(i);
          if (w < 0) {
            mode(i) = ModeDriedOut;
            ++acc;
          }
        }
      },
      changes);
  return changes;
}

// New state from the solved vapour density. The bridge liquid follows its (linear) law; the
// exchange rate is taken from the exact discrete vapour balance of the cell,
//   V mdot = inflow(rho_v) - eps V (rho_v - rho_v^n)/dt,
// and the adsorbed moisture takes the rest, so each cell's water balance closes to round-off. The
// solver residual (relative 1e-12 of the step's change) thereby lands in the solids, which hold
// ~99 % of the water, instead of being amplified in the vapour by G dt / eps.
template <class Exec>
void update_moisture(const Exec& exec, Index n, Real dt, const ConstScalarField& vol, const ConstScalarField& eps,
                     const ConstScalarField& rhob, const ConstScalarField& rv_sol, const ConstScalarField& inflow,
                     const ConstScalarField& rv_old, const ConstScalarField& X_old, const ConstScalarField& W_old,
                     const ConstScalarField& gc, const ConstScalarField& sc, const ConstIndexView& mode,
                     const ScalarField& rv, const ScalarField& X, const ScalarField& W, const ScalarField& mdot) {
  Kokkos::parallel_for(
      GF_LABEL("bag::update_moisture"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
        const Real rb = rhob(i), e = eps(i);
        if (!(e > 0 && rb > 0)) {
          rv(i) = X(i) = W(i) = mdot(i) = 0;
          return;
        }
        const Real r = rv_sol(i);
        const int m = mode(i);
        const Real w =
            m == ModeCondensing ? W_old(i) + dt * (gc(i) * r + sc(i)) / rb : (m == ModeDriedOut ? 0.0 : W_old(i));
        const Real md = inflow(i) / vol(i) - e * (r - rv_old(i)) / dt;
        rv(i) = r;
        W(i) = w;
        X(i) = X_old(i) + dt * md / rb - (w - W_old(i));
        mdot(i) = md;
      });
}

// u = u_old + dt (inflow + V src) / C: the new state from the exact discrete balance.
template <class Exec>
void conservative_update(const Exec& exec, Index n, Real dt, const ConstScalarField& capacity_per_vol, const ConstScalarField& vol,
                         const ConstScalarField& u_old, const ConstScalarField& inflow, const ConstScalarField& src,
                         Real src_scale, const ScalarField& u) {
  Kokkos::parallel_for(
      GF_LABEL("bag::conservative_update"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
        const Real c = capacity_per_vol(i);
        if (!(c > 0)) {
          u(i) = 0;
          return;
        }
        const Real v = vol(i);
        u(i) = u_old(i) + dt * (inflow(i) + src_scale * v * src(i)) / (c * v);
      });
}

}  // namespace

BagModel::BagModel(const Mesh& mesh, BagSettings settings) : mesh_(&mesh), settings_(std::move(settings)) {
  n_ = mesh.n_owned;
  small_ = GRANFLOW_HAS_SMALL_EXEC_SPACE && n_ < settings_.serial_below_cells;
  const int nreg = static_cast<int>(settings_.regions.size());
  if (nreg == 0) throw InputError("bag model: no region properties given");
  if (!(settings_.moisture.deliquescence_activity > 0 && settings_.moisture.deliquescence_activity <= 1))
    throw InputError("bag model: deliquescence activity must lie in (0, 1]");
  heat_ = ImplicitDiffusion(mesh, "temperature", settings_.solver);
  vap_ = ImplicitDiffusion(mesh, "vapour_density", settings_.solver);

  vol_ = mesh.cell_volume;
  eps_ = field("voidage", n_);
  rhob_ = field("bulk_density", n_);
  rhoc_ = field("heat_capacity", n_);
  kcell_ = field("conductivity", n_);
  gamma_v_ = field("vapour_diffusivity", n_);
  {
    auto reg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_region);
    auto he = Kokkos::create_mirror_view(eps_);
    auto hb = Kokkos::create_mirror_view(rhob_);
    auto hc = Kokkos::create_mirror_view(rhoc_);
    auto hk = Kokkos::create_mirror_view(kcell_);
    for (Index i = 0; i < n_; ++i) {
      const int r = reg(i);
      if (r < 0 || r >= nreg)
        throw InputError("bag model: cell " + std::to_string(i) + " is in region " + std::to_string(r) +
                         " which has no properties");
      const RegionProps& p = settings_.regions[r];
      he(i) = p.moist() ? p.voidage : 0.0;
      hb(i) = p.moist() ? (1.0 - p.voidage) * p.solid_density : 0.0;
      hc(i) = p.heat_capacity;
      hk(i) = p.conductivity;
    }
    Kokkos::deep_copy(eps_, he);
    Kokkos::deep_copy(rhob_, hb);
    Kokkos::deep_copy(rhoc_, hc);
    Kokkos::deep_copy(kcell_, hk);
  }
  for (const HeatBC& bc : settings_.heat_bcs) bc_patch_.push_back(&mesh.patch(bc.patch));

  T_ = field("T", n_);
  rv_ = field("rho_v", n_);
  X_ = field("X", n_);
  W_ = field("W", n_);
  S_ = field("bridge_mass", n_);
  neck_ = field("neck_radius", n_);
  sigma_ = field("strength", n_);
  mdot_ = field("mdot", n_);
  T_old_ = field("T_old", n_);
  rv_old_ = field("rho_v_old", n_);
  X_old_ = field("X_old", n_);
  W_old_ = field("W_old", n_);
  T_m_ = field("T_lin", n_);
  rv_star_ = field("rho_v_lin", n_);
  rv_sol_ = field("rho_v_solved", n_);
  T_sol_ = field("T_solved", n_);
  ga_ = field("ga", n_);
  sa_ = field("sa", n_);
  gc_ = field("gc", n_);
  sc_ = field("sc", n_);
  cap_ = field("capacity", n_);
  rhs_ = field("rhs", n_);
  inflow_ = field("inflow", n_);
  mode_ = IndexView("granflow::bag::condensation_mode", n_);
  limit_ = IndexView("granflow::bag::positivity_limit", n_);
  T_bk_ = field("T_backup", n_);
  rv_bk_ = field("rho_v_backup", n_);
  X_bk_ = field("X_backup", n_);
  W_bk_ = field("W_backup", n_);
  S_bk_ = field("bridge_mass_backup", n_);
  neck_bk_ = field("neck_radius_backup", n_);
  sigma_bk_ = field("strength_backup", n_);
  mdot_bk_ = field("mdot_backup", n_);
  mode_bk_ = IndexView("granflow::bag::condensation_mode_backup", n_);

  heat_.set_diffusivity(kcell_);  // constant conductivities: face terms once
}

void BagModel::initialise_equilibrium(Real temp_k, Real x0) {
  const MoistureProps& mp = settings_.moisture;
  const Real ac = mp.deliquescence_activity;
  if (mp.isotherm.k_of(temp_k) * ac >= 1.0)
    throw InputError("bag model: GAB K(T) a_c >= 1 at the initial temperature; the isotherm diverges");
  Real a = gab_inverse(mp.isotherm, x0, temp_k, ac);
  Real x = x0, w = 0;
  if (a < 0) {  // above the deliquescence point: the excess is bridge liquid at a = a_c
    a = ac;
    x = mp.isotherm.x_eq(ac, temp_k);
    w = x0 - x;
  }
  const Real rv0 = a * saturation_vapour_density(temp_k);
  T0_ = temp_k;
  Kokkos::deep_copy(T_, temp_k);
  const Index n = n_;
  auto eps = eps_;
  auto rhob = rhob_;
  auto rv = rv_;
  auto X = X_;
  auto W = W_;
  auto mode = mode_;
  Kokkos::parallel_for(
      GF_LABEL("bag::initialise"), CellPolicy(0, n), KOKKOS_LAMBDA(Index i) {
        const bool moist = eps(i) > 0 && rhob(i) > 0;
        rv(i) = moist ? rv0 : 0.0;
        X(i) = moist ? x : 0.0;
        W(i) = moist ? w : 0.0;
        mode(i) = (moist && w > 0) ? ModeCondensing : ModeOff;
      });
  Kokkos::deep_copy(S_, 0.0);
  Kokkos::deep_copy(neck_, 0.0);
  Kokkos::deep_copy(sigma_, 0.0);
  Kokkos::deep_copy(mdot_, 0.0);
  heat_in_ = heat_gross_ = 0;
  const BagDiagnostics d = diagnostics();
  water0_ = d.water_total;
  energy0_ = d.energy;
}

void BagModel::visit(StateArchive& a) {
  a.view("T", T_);
  a.view("rho_v", rv_);
  a.view("X", X_);
  a.view("W", W_);
  a.view("bridge_mass", S_);
  a.view("neck_radius", neck_);
  a.view("strength", sigma_);
  a.view("mdot", mdot_);
  a.view("mode", mode_);
  a("T0", T0_);
  a("water0", water0_);
  a("energy0", energy0_);
  a("heat_in", heat_in_);
  a("heat_gross", heat_gross_);
}

template <class Exec>
void BagModel::set_heat_bcs(const Exec& exec, Real t_mid) {
  for (std::size_t k = 0; k < settings_.heat_bcs.size(); ++k) {
    const HeatBC& bc = settings_.heat_bcs[k];
    const Patch& p = *bc_patch_[k];
    switch (bc.kind) {
      case HeatBCKind::Adiabatic:
        heat_.set_zero_flux(exec, p);
        break;
      case HeatBCKind::Fixed:
        heat_.set_fixed_value(exec, p, bc.ambient.temperature_k(t_mid));
        break;
      case HeatBCKind::Film:
        heat_.set_film(exec, p, bc.film_coefficient, bc.ambient.temperature_k(t_mid));
        break;
    }
  }
}

// The state a failed (sub-)step must be undone to: to_backup copies it aside, else back.
void BagModel::copy_backup(bool to_backup) {
  auto cp = [to_backup](const auto& live, const auto& bk) {
    if (to_backup)
      Kokkos::deep_copy(bk, live);
    else
      Kokkos::deep_copy(live, bk);
  };
  cp(T_, T_bk_);
  cp(rv_, rv_bk_);
  cp(X_, X_bk_);
  cp(W_, W_bk_);
  cp(S_, S_bk_);
  cp(neck_, neck_bk_);
  cp(sigma_, sigma_bk_);
  cp(mdot_, mdot_bk_);
  cp(mode_, mode_bk_);
  if (to_backup) {
    heat_in_bk_ = heat_in_;
    heat_gross_bk_ = heat_gross_;
  } else {
    heat_in_ = heat_in_bk_;
    heat_gross_ = heat_gross_bk_;
  }
}

// Step with retry: a failed (sub-)step is undone and the rest of the interval is walked in
// sub-steps of half the size (each halving counted), never coarsening again within this step, so
// the result depends only on the state and dt (a restart reproduces it bitwise). The message of a
// failure that persists at dt / 2^max_step_halvings says how far the halving went.
StepStats BagModel::step(Real t, Real dt) {
  const int max_h = settings_.max_step_halvings;
  if (max_h <= 0) return advance(t, dt);
  StepStats total;
  total.sub_steps = 0;
  const Real t_end = t + dt;
  Real tau = t, h = dt;
  int level = 0;
  while (tau < t_end) {
    const bool last = level == 0 || tau + h >= t_end - 1e-9 * h;
    const Real hh = last ? t_end - tau : h;
    copy_backup(true);
    try {
      const StepStats s = advance(tau, hh);
      total.vapour_solves += s.vapour_solves;
      total.vapour_iterations += s.vapour_iterations;
      total.heat_iterations += s.heat_iterations;
      total.condensing_cells = std::max(total.condensing_cells, s.condensing_cells);
      ++total.sub_steps;
      tau = last ? t_end : tau + hh;
    } catch (const NumericalError& e) {
      copy_backup(false);
      if (level >= max_h) {
        std::ostringstream os;
        os << e.what() << " (still failing after " << level << " step halvings, at a sub-step of " << hh << " s)";
        throw NumericalError(os.str());
      }
      ++level;
      ++total.halvings;
      h = 0.5 * hh;
    }
  }
  return total;
}

StepStats BagModel::advance(Real t, Real dt) {
#if GRANFLOW_HAS_SMALL_EXEC_SPACE
  if (small_) {
    ExecSpace().fence();  // whatever ExecSpace wrote into the state (initialisation, a restore)
    return advance_on(SmallExecSpace(), t, dt);
  }
#endif
  return advance_on(ExecSpace(), t, dt);
}

template <class Exec>
StepStats BagModel::advance_on(const Exec& exec, Real t, Real dt) {
  StepStats st;
  const Index n = n_;
  const MoistureProps& mp = settings_.moisture;
  Kokkos::deep_copy(exec, T_old_, T_);
  Kokkos::deep_copy(exec, rv_old_, rv_);
  Kokkos::deep_copy(exec, X_old_, X_);
  Kokkos::deep_copy(exec, W_old_, W_);
  // Boundary values at the middle of the step: exact for a square wave (steps end on its
  // switches) and second order for smooth schedules.
  set_heat_bcs(exec, t + 0.5 * dt);
  {
    auto W_old = W_old_;
    auto eps = eps_;
    auto mode = mode_;
    auto limit = limit_;
    Kokkos::parallel_for(
        GF_LABEL("bag::reset_modes"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
          mode(i) = (eps(i) > 0 && W_old(i) > 0) ? ModeCondensing : ModeOff;
          limit(i) = 0;
        });
  }
  Real q_rate = 0;
  try {
    for (int pass = 0; pass < settings_.picard_passes; ++pass) {
      // Linearisation point: the step's start on the first pass, the latest iterate afterwards.
      Kokkos::deep_copy(exec, T_m_, pass == 0 ? T_old_ : T_);
      Kokkos::deep_copy(exec, rv_star_, pass == 0 ? rv_old_ : rv_);
      {
        auto T_m = T_m_;
        auto eps = eps_;
        auto gam = gamma_v_;
        const VapourDiffusivity dv = mp.vapour;
        const Real p = mp.tortuosity_exponent;
        Kokkos::parallel_for(
            GF_LABEL("bag::vapour_diffusivity"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
              const Real e = eps(i);
              gam(i) = e > 0 ? dv(T_m(i)) * math::pow(e, p) : 0.0;
            });
        vap_.set_diffusivity(exec, gamma_v_);
      }
      Kokkos::deep_copy(exec, rv_sol_, rv_star_);
      int as = 0;
      for (;; ++as) {
        exchange_coefficients(exec, n, mp, dt, vol_, eps_, rhob_, T_m_, rv_star_, rv_old_, X_old_, W_old_, mode_, limit_, ga_, sa_,
                              gc_, sc_, cap_, rhs_);
        const SolveStats s = vap_.solve(exec, cap_, rhs_, rv_sol_);
        ++st.vapour_solves;
        st.vapour_iterations += s.iterations;
        const Index changes = update_condensation_modes(exec, n, mp, dt, eps_, rhob_, T_m_, rv_sol_, X_old_, W_old_, ga_, sa_,
                                                        gc_, sc_, mode_, limit_);
        if (changes == 0) break;
        if (as + 1 >= settings_.active_set_iterations) {
          std::ostringstream os;
          os << "bag model: the condensation active set did not settle after " << settings_.active_set_iterations
             << " re-solves at t = " << t << " s (dt = " << dt << " s); " << changes
             << " cells still switching. Reduce time.dt_s.";
          throw NumericalError(os.str());
        }
      }
      vap_.net_inflow(exec, rv_sol_, inflow_);
      update_moisture(exec, n, dt, vol_, eps_, rhob_, rv_sol_, inflow_, rv_old_, X_old_, W_old_, gc_, sc_, mode_, rv_, X_, W_,
                      mdot_);

      // Heat with the latent heat of the exchanged mass as a known source.
      {
        auto rhoc = rhoc_;
        auto vol = vol_;
        auto T_old = T_old_;
        auto mdot = mdot_;
        auto cap = cap_;
        auto rhs = rhs_;
        const Real L = mp.latent_heat;
        Kokkos::parallel_for(
            GF_LABEL("bag::heat_rows"), Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(Index i) {
              const Real c = rhoc(i) * vol(i) / dt;
              cap(i) = c;
              rhs(i) = c * T_old(i) + L * vol(i) * mdot(i);
            });
      }
      Kokkos::deep_copy(exec, T_sol_, T_);
      const SolveStats sh = heat_.solve(exec, cap_, rhs_, T_sol_);
      st.heat_iterations += sh.iterations;
      heat_.net_inflow(exec, T_sol_, inflow_);
      conservative_update(exec, n, dt, rhoc_, vol_, T_old_, inflow_, mdot_, mp.latent_heat, T_);
      if (pass + 1 == settings_.picard_passes) q_rate = heat_.boundary_inflow(exec, T_sol_);
    }
  } catch (const NumericalError& e) {
    std::ostringstream os;
    os << e.what() << "; during the step from t = " << t << " s to " << t + dt << " s";
    throw NumericalError(os.str());
  }
  heat_in_ += dt * q_rate;
  heat_gross_ += dt * std::fabs(q_rate);

  // Bridges: solute crystallises where the solids lost moisture this step.
  {
    auto eps = eps_;
    auto X = X_;
    auto W = W_;
    auto X_old = X_old_;
    auto W_old = W_old_;
    auto S = S_;
    auto neck = neck_;
    auto sigma = sigma_;
    const BridgeModel bm = settings_.bridges;
    Kokkos::parallel_reduce(
        GF_LABEL("bag::bridges"), Kokkos::RangePolicy<Exec>(exec, 0, n),
        KOKKOS_LAMBDA(Index i, int& wet) {
          const Real e = eps(i);
          if (!(e > 0)) return;
          const Real loss = (X_old(i) + W_old(i)) - (X(i) + W(i));
          S(i) += bm.deposited(loss);
          const Real b = bm.neck_radius(S(i), e);
          neck(i) = b;
          sigma(i) = bm.rumpf_strength(b, e);
          if (W(i) > 0) ++wet;
        },
        st.condensing_cells);
  }
  check_state(exec, t + dt);
  return st;
}

namespace {
// First cell with a non-finite, negative or supersaturated (without bridge liquid) state, or n.
// A free function: nvcc rejects device lambdas in private member functions (check_state).
template <class Exec>
Index first_bad_cell(const Exec& exec, Index n, const ConstScalarField& T, const ConstScalarField& rv, const ConstScalarField& X,
                     const ConstScalarField& W, const ConstScalarField& S, const ConstScalarField& eps) {
  Index bad = n;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::check_state"), Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i, Index & first) {
        bool ok = math::isfinite(T(i)) && T(i) > 0;
        if (eps(i) > 0) {
          ok = ok && math::isfinite(rv(i)) && math::isfinite(X(i)) && math::isfinite(W(i)) && math::isfinite(S(i));
          ok = ok && rv(i) >= 0 && X(i) >= 0 && W(i) >= 0;
          // Supersaturated without bridge liquid (mode off, or dried out within the step).
          if (ok && !(W(i) > 0) && rv(i) > saturation_vapour_density(T(i)) * (1.0 + 1e-6)) ok = false;
        }
        if (!ok && i < first) first = i;
      },
      Kokkos::Min<Index>(bad));
  return bad;
}
}  // namespace

template <class Exec>
void BagModel::check_state(const Exec& exec, Real t) const {
  const Index n = n_;
  const Index bad = first_bad_cell(exec, n, T_, rv_, X_, W_, S_, eps_);
  if (bad >= n) return;  // the Min reducer starts at the largest Index
  auto sub = [&](const ScalarField& f) { return value_at(f, bad); };
  const Real tv = sub(T_), rvv = sub(rv_), xv = sub(X_), wv = sub(W_), sv = sub(S_);
  std::string what;
  if (!std::isfinite(tv) || !(tv > 0))
    what = "temperature = " + std::to_string(tv) + " K";
  else if (!std::isfinite(rvv))
    what = "vapour density is not finite";
  else if (!std::isfinite(xv))
    what = "adsorbed moisture X is not finite";
  else if (!std::isfinite(wv))
    what = "bridge liquid W is not finite";
  else if (!std::isfinite(sv))
    what = "solid-bridge mass is not finite";
  else if (rvv < 0)
    what = "negative vapour density " + std::to_string(rvv) + " kg/m^3";
  else if (xv < 0)
    what = "negative adsorbed moisture X = " + std::to_string(xv);
  else if (wv < 0)
    what = "negative bridge liquid W = " + std::to_string(wv);
  else {
    std::ostringstream os;
    os << "relative humidity " << rvv / saturation_vapour_density(tv) << " > 1 without condensation";
    what = os.str();
  }
  const auto& c = mesh_->cell_centroid_host;
  std::ostringstream os;
  os << "bag model: " << what << " in cell " << bad << " at (" << c(bad, 0) << ", " << c(bad, 1) << ", " << c(bad, 2)
     << ") m, t = " << t << " s. The time step may be too large for the isotherm linearisation.";
  throw NumericalError(os.str());
}

Real BagModel::value_at(const ScalarField& f, Index cell) const {
  Real v = 0;
  Kokkos::deep_copy(v, Kokkos::subview(f, cell));
  return v;
}

ScalarField BagModel::relative_humidity_field() const {
  ScalarField rh("granflow::bag::relative_humidity", n_);
  auto T = T_;
  auto rv = rv_;
  auto eps = eps_;
  Kokkos::parallel_for(
      GF_LABEL("bag::relative_humidity"), CellPolicy(0, n_),
      KOKKOS_LAMBDA(Index i) { rh(i) = eps(i) > 0 ? rv(i) / saturation_vapour_density(T(i)) : 0.0; });
  return rh;
}

BagDiagnostics BagModel::diagnostics() const {
  BagDiagnostics d;
  const Index n = n_;
  auto vol = vol_;
  auto eps = eps_;
  auto rhob = rhob_;
  auto rhoc = rhoc_;
  auto rv = rv_;
  auto X = X_;
  auto W = W_;
  auto T = T_;
  auto sigma = sigma_;
  const Real T0 = T0_;
  const Real L = settings_.moisture.latent_heat;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::water_vapour"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) { a += vol(i) * eps(i) * rv(i); }, d.water_vapour);
  Kokkos::parallel_reduce(
      GF_LABEL("bag::water_adsorbed"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) { a += vol(i) * rhob(i) * X(i); }, d.water_adsorbed);
  Kokkos::parallel_reduce(
      GF_LABEL("bag::water_liquid"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) { a += vol(i) * rhob(i) * W(i); }, d.water_liquid);
  d.water_total = d.water_vapour + d.water_adsorbed + d.water_liquid;
  Real sensible = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::sensible_energy"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) { a += rhoc(i) * vol(i) * (T(i) - T0); }, sensible);
  d.energy = sensible + L * d.water_vapour;
  using ML = Kokkos::MaxLoc<Real, Index>;
  typename ML::value_type mx;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::max_strength"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, typename ML::value_type & a) {
        if (sigma(i) > a.val || (sigma(i) == a.val && i < a.loc)) {
          a.val = sigma(i);
          a.loc = i;
        }
      },
      ML(mx));
  d.max_strength = mx.val;
  d.max_strength_cell = mx.loc;
  Real mmax = 0, mmin = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("bag::max_moisture"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) {
        if (eps(i) > 0) a = math::max(a, X(i) + W(i));
      },
      Kokkos::Max<Real>(mmax));
  Kokkos::parallel_reduce(
      GF_LABEL("bag::min_moisture"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i, Real & a) {
        if (eps(i) > 0) a = math::min(a, X(i) + W(i));
      },
      Kokkos::Min<Real>(mmin));
  d.max_moisture = mmax;
  d.min_moisture = mmin;
  return d;
}

}  // namespace granflow::caking
