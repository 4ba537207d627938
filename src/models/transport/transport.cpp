// SPDX-License-Identifier: BSD-3-Clause
// Transport driver: SSP-RK stages of flux -> limit -> gather, boundary accounting, guards.
#include "models/transport/transport.hpp"

#include <sstream>
#include <type_traits>

#include "core/comm.hpp"
#include "core/compensated_sum.hpp"
#include "core/error.hpp"
#include "core/halo.hpp"
#include "core/partition.hpp"
#include "kernels/cell_update.hpp"
#include "kernels/flux_limiter.hpp"
#include "kernels/fused_stage.hpp"
#include "kernels/guards.hpp"

namespace granflow {

namespace transport_detail {
// Sum of F(f, k) over faces [begin, end). A free function: nvcc rejects device lambdas in private
// member functions such as Transport::stage.
// Compensated, so the patch sums of a decomposed run match the 1-rank ones to ~1e-16.
template <class E>
Real face_range_sum(const E& exec, const FaceFieldIn<MemOf<E>>& F, int k, Index begin, Index end) {
  CompensatedSum s;
  Kokkos::parallel_reduce(
      GF_LABEL("boundary_flux_sum"), Kokkos::RangePolicy<E>(exec, begin, end),
      KOKKOS_LAMBDA(const Index f, CompensatedSum& acc) { acc.add(F(f, k)); }, NeumaierSum<>(s));
  return s.value();
}

// The per-(patch, class) sums of the boundary fluxes in one launch: a reduction over all boundary
// faces into kMaxSlots compensated accumulators (slot of class k on patch p: patch_slot(p) + k).
// Each slot adds its faces in face order, as face_range_sum does per slot; on the Serial backend
// the results are bitwise those of face_range_sum.
constexpr int kMaxSlots = 32;
struct SlotSums {
  CompensatedSum v[kMaxSlots];
};
struct SlotSumReducer {
  using reducer = SlotSumReducer;
  using value_type = SlotSums;
  using result_view_type = Kokkos::View<value_type, Kokkos::HostSpace, Kokkos::MemoryUnmanaged>;
  value_type& value;
  KOKKOS_INLINE_FUNCTION explicit SlotSumReducer(value_type& v) : value(v) {}
  KOKKOS_INLINE_FUNCTION void join(value_type& dest, const value_type& src) const {
    for (int i = 0; i < kMaxSlots; ++i) dest.v[i].add(src.v[i]);
  }
  KOKKOS_INLINE_FUNCTION void join(volatile value_type& dest, const volatile value_type& src) const {
    for (int i = 0; i < kMaxSlots; ++i) {
      CompensatedSum d, o;
      d.s = dest.v[i].s;
      d.c = dest.v[i].c;
      o.s = src.v[i].s;
      o.c = src.v[i].c;
      d.add(o);
      dest.v[i].s = d.s;
      dest.v[i].c = d.c;
    }
  }
  KOKKOS_INLINE_FUNCTION void init(value_type& v) const {
    for (int i = 0; i < kMaxSlots; ++i) v.v[i].s = v.v[i].c = 0;
  }
  KOKKOS_INLINE_FUNCTION value_type& reference() const { return value; }
  KOKKOS_INLINE_FUNCTION result_view_type view() const { return result_view_type(&value); }
  KOKKOS_INLINE_FUNCTION bool references_scalar() const { return true; }
};

template <class E>
std::vector<Real> boundary_slot_sums(const E& exec, const FaceFieldIn<MemOf<E>>& F, const ConstIndexViewIn<MemOf<E>>& patch_of,
                                     const Kokkos::View<const int*, Layout, MemOf<E>>& patch_slot, Index nif, Index nf,
                                     int n_slots) {
  const Index ncls = static_cast<Index>(F.extent(1));
  SlotSums r;
  Kokkos::parallel_reduce(
      GF_LABEL("boundary_flux_sums"), Kokkos::RangePolicy<E>(exec, nif, nf),
      KOKKOS_LAMBDA(const Index f, SlotSums& acc) {
        const Index p = patch_of(f - nif);
        if (p < 0 || patch_slot(p) < 0) return;
        const int s0 = patch_slot(p);
        for (Index k = 0; k < ncls; ++k) acc.v[s0 + k].add(F(f, k));
      },
      SlotSumReducer(r));
  std::vector<Real> out(static_cast<std::size_t>(n_slots));
  for (int i = 0; i < n_slots; ++i) out[i] = r.v[i].value();
  return out;
}

// The halo exchanges Views of the default memory space; a Transport on another space (a test
// instance, tests/backends.hpp) runs on one rank only (set_parallel refuses it).
template <class V>
void halo_exchange(const Halo* halo, const V& v) {
  if constexpr (std::is_same_v<typename V::memory_space, MemSpace>)
    halo->exchange(v);
  else
    throw Error("Transport: halo exchange needs fields in the default memory space");
}
}  // namespace transport_detail

TransportOptions read_transport_options(const CaseNode& t, Real default_phi_max, const std::string& default_reconstruction) {
  TransportOptions o;
  const std::string scheme = t.choice("scheme", "muscl", {"upwind", "muscl"});
  const std::string lim = t.choice("limiter", "van_leer", {"minmod", "van_leer", "superbee"});
  if (scheme == "upwind")
    o.limiter = kernels::Limiter::Upwind;
  else
    o.limiter = lim == "minmod" ? kernels::Limiter::Minmod
                                : (lim == "superbee" ? kernels::Limiter::Superbee : kernels::Limiter::VanLeer);
  o.gradient = t.choice("gradient", "least_squares", {"least_squares", "green_gauss"}) == "green_gauss"
                   ? kernels::GradientScheme::GreenGauss
                   : kernels::GradientScheme::LeastSquares;
  const std::string ti = t.choice("time_integration", "ssp_rk2", {"euler", "ssp_rk2", "ssp_rk3"});
  o.rk_order = ti == "euler" ? 1 : (ti == "ssp_rk2" ? 2 : 3);
  o.cfl = t.number("cfl", 0.5, Range{0.0, 1.0, true, false});
  o.phi_max = t.number("phi_max", default_phi_max, Range::open_unit());
  if (o.limiter != kernels::Limiter::Upwind)
    o.composition = t.choice("reconstruction", default_reconstruction, {"fractions", "composition"}) == "composition";
  return o;
}

std::vector<PatchBC> read_boundaries(const CaseNode& b, const Mesh& mesh, int n_classes, Real phi_max) {
  std::vector<PatchBC> out(mesh.patches.size());
  std::vector<std::string> names;
  for (const auto& p : mesh.patches) names.push_back(p.name);
  for (const std::string& key : b.keys()) {
    const Patch* p = mesh.find_patch(key);
    if (!p) {
      std::string msg = "the mesh has no patch named '" + key + "'; patches:";
      for (const auto& n : names) msg += " " + n;
      const std::string m = closest_match(key, names);
      if (!m.empty()) msg += " (did you mean '" + m + "'?)";
      b.fail(key, msg);
    }
    const std::size_t idx = static_cast<std::size_t>(p - mesh.patches.data());
    const CaseNode e = b.child(key);
    const std::string type = e.choice("type", {"wall", "symmetry", "inflow", "outflow"});
    PatchBC& bc = out[idx];
    bc.kind = type == "wall" ? BCKind::Wall
                             : (type == "symmetry" ? BCKind::Symmetry : (type == "inflow" ? BCKind::Inflow : BCKind::Outflow));
    if (bc.kind == BCKind::Inflow) {
      bc.inflow_fractions = e.numbers("fractions", Range::unit(), n_classes, n_classes);
      double s = 0;
      for (double v : bc.inflow_fractions) s += v;
      if (s > phi_max + 1e-12) {
        std::ostringstream os;
        os << "inflow fractions sum to " << s << ", above the packing limit phi_max = " << phi_max;
        e.fail("fractions", os.str());
      }
    }
  }
  return out;
}

template <class E>
TransportT<E>::TransportT(const Mesh& mesh, int n_classes, TransportOptions opt, std::vector<PatchBC> bcs, bool with_exchange)
    : mesh_(mesh), mv_(mesh.template views_in<M>()), ncls_(n_classes), opt_(opt), bcs_(std::move(bcs)) {
  if (bcs_.size() != mesh.patches.size()) throw Error("Transport: one boundary condition per patch is needed");
  const auto noinit = Kokkos::WithoutInitializing;
  F_ = FaceFieldIn<M>(Kokkos::view_alloc(GF_LABEL("face_flux"), noinit), mesh.n_faces, ncls_);
  if (with_exchange) G_ = FaceFieldIn<M>(Kokkos::view_alloc(GF_LABEL("exchange_flux"), noinit), mesh.n_faces, ncls_);  // zeroed per stage
  if (opt_.limiter != kernels::Limiter::Upwind) {
    grad_ = GradFieldIn<M>(Kokkos::view_alloc(GF_LABEL("fraction_gradient"), noinit), mesh.n_local, ncls_);
    if (opt_.gradient == kernels::GradientScheme::LeastSquares) {
      lsq_ = kernels::LsqGeometryIn<M>(Kokkos::view_alloc(GF_LABEL("least_squares_geometry"), noinit), mesh.n_owned);
      kernels::least_squares_geometry(exec_, mv_, lsq_);
    }
  }
  if (opt_.limiter != kernels::Limiter::Upwind && opt_.composition) {
    comp_ = CellFieldIn<M>(Kokkos::view_alloc(GF_LABEL("composition"), noinit), mesh.n_local, ncls_);
    theta_ = ScalarFieldIn<M>(Kokkos::view_alloc(GF_LABEL("outflow_share"), noinit), mesh.n_local);
  }
  q1_ = CellFieldIn<M>(Kokkos::view_alloc(GF_LABEL("rk_stage1"), noinit), mesh.n_local, ncls_);
  if (opt_.rk_order >= 3) q2_ = CellFieldIn<M>(Kokkos::view_alloc(GF_LABEL("rk_stage2"), noinit), mesh.n_local, ncls_);
  beta_ = CellFieldIn<M>(Kokkos::view_alloc(GF_LABEL("limiter_beta"), noinit), mesh.n_local, ncls_);
  alpha_a_ = ScalarFieldIn<M>(Kokkos::view_alloc(GF_LABEL("limiter_alpha_a"), noinit), mesh.n_local);
  alpha_b_ = ScalarFieldIn<M>(Kokkos::view_alloc(GF_LABEL("limiter_alpha_b"), noinit), mesh.n_local);
  outflow_.assign(mesh.patches.size(), std::vector<double>(ncls_, 0.0));
  // The boundary tables: patch of each boundary face, patch kinds, inflow fractions, sum slots.
  const Index nb = mesh.n_faces - mesh.n_interior_faces;
  const Index np = static_cast<Index>(bcs_.size());
  patch_of_ = IndexViewIn<M>(GF_LABEL("boundary_face_patch"), nb);
  patch_kind_ = Kokkos::View<int*, Layout, M>(GF_LABEL("patch_kind"), np);
  patch_inflow_ = Kokkos::View<Real**, ClassLayout, M>(GF_LABEL("patch_inflow_fractions"), np, ncls_);
  patch_slot_ = Kokkos::View<int*, Layout, M>(GF_LABEL("patch_sum_slot"), np);
  auto h_of = Kokkos::create_mirror_view(patch_of_);
  auto h_kind = Kokkos::create_mirror_view(patch_kind_);
  auto h_in = Kokkos::create_mirror_view(patch_inflow_);
  auto h_slot = Kokkos::create_mirror_view(patch_slot_);
  for (Index f = 0; f < nb; ++f) h_of(f) = -1;
  for (Index p = 0; p < np; ++p) {
    const Patch& pa = mesh.patches[p];
    for (Index f = pa.face_begin; f < pa.face_end; ++f) h_of(f - mesh.n_interior_faces) = p;
    const BCKind k = bcs_[p].kind;
    h_kind(p) = static_cast<int>(k == BCKind::Inflow    ? kernels::BoundaryFlux::Inflow
                                 : k == BCKind::Outflow ? kernels::BoundaryFlux::Outflow
                                                        : kernels::BoundaryFlux::Zero);
    for (int c = 0; c < ncls_; ++c) h_in(p, c) = k == BCKind::Inflow ? bcs_[p].inflow_fractions[c] : 0.0;
    const bool summed = k == BCKind::Inflow || k == BCKind::Outflow;
    h_slot(p) = summed ? n_slots_ : -1;
    if (summed) n_slots_ += ncls_;
  }
  Kokkos::deep_copy(patch_of_, h_of);
  Kokkos::deep_copy(patch_kind_, h_kind);
  Kokkos::deep_copy(patch_inflow_, h_in);
  Kokkos::deep_copy(patch_slot_, h_slot);
}

template <class E>
void TransportT<E>::set_parallel(const Comm* comm, const Halo* halo, const Decomposition* dec) {
  if (!comm || !halo || !dec) throw Error("Transport::set_parallel: communicator, halo and decomposition are needed");
  if constexpr (!std::is_same_v<M, MemSpace>) throw Error("Transport::set_parallel: only on the default memory space");
  if (static_cast<Index>(dec->cell_gid.size()) != mesh_.n_local)
    throw Error("Transport::set_parallel: the decomposition is not the one of this mesh");
  comm_ = comm;
  halo_ = halo;
  dec_ = dec;
}

template <class E>
std::size_t TransportT<E>::device_bytes() const {
  return sizeof(Real) * (F_.span() + G_.span() + grad_.span() + comp_.span() + theta_.span() + q1_.span() + q2_.span() +
                         beta_.span() + alpha_a_.span() + alpha_b_.span() + patch_inflow_.span() + lsq_.span()) +
         sizeof(Index) * patch_of_.span() + sizeof(int) * (patch_kind_.span() + patch_slot_.span());
}

template <class E>
Real TransportT<E>::stable_dt(const ConstScalarFieldIn<M>& U) const {
  Real rate = kernels::max_outflow_rate(exec_, mv_, U);  // max over cells of outflow / volume [1/s]
  if (parallel()) rate = comm_->max(rate);  // a max is exact: the same dt on every rank count
  return rate > 0 ? opt_.cfl / rate : 1e300;
}

template <class E>
void TransportT<E>::add_boundary_outflow(Real weight, Real dt) {
  // Per patch and class: sum_f F over the patch, added with the stage's weight in the RK
  // combination. One launch for all slots when they fit, else one per slot.
  std::vector<double> part;
  if (n_slots_ <= transport_detail::kMaxSlots) {
    if (n_slots_ > 0)
      part = transport_detail::boundary_slot_sums(exec_, F_, patch_of_, patch_slot_, mesh_.n_interior_faces, mesh_.n_faces,
                                                  n_slots_);
  } else {
    for (std::size_t p = 0; p < bcs_.size(); ++p) {
      const Patch& pa = mesh_.patches[p];
      if (bcs_[p].kind == BCKind::Wall || bcs_[p].kind == BCKind::Symmetry) continue;
      for (int k = 0; k < ncls_; ++k)
        part.push_back(pa.size() == 0 ? 0.0 : transport_detail::face_range_sum(exec_, F_, k, pa.face_begin, pa.face_end));
    }
  }
  // Across ranks: per-rank sums of the faces each rank owns (every boundary face has exactly one
  // owner), added in rank order: one collective per stage whatever the local patch sizes.
  if (parallel() && !part.empty()) part = comm_->sum_ordered(part);
  std::size_t i = 0;
  for (std::size_t p = 0; p < bcs_.size(); ++p) {
    if (bcs_[p].kind == BCKind::Wall || bcs_[p].kind == BCKind::Symmetry) continue;
    for (int k = 0; k < ncls_; ++k) outflow_[p][k] += weight * dt * part[i++];
  }
}

template <class E>
template <class Flux>
bool TransportT<E>::fused(const Flux& flux, const ConstCellFieldIn<M>& q_base, const ConstCellFieldIn<M>& q_in, Real a, Real b,
                          Real dt, const ConstScalarFieldIn<M>& U, const CellFieldIn<M>& q_out, const CellFieldIn<M>& q_spare) {
  // The in-place stage writes its speculative result into the spare array and copies it over
  // q_base only once the limiter is known to have nothing to do.
  const bool in_place = q_out.data() == q_base.data();
  const CellFieldIn<M> target = in_place ? q_spare : q_out;
  Index n_limited = kernels::fused_stage(exec_, mv_, flux, U, F_, G_, q_base, q_in, dt, a, b, opt_.phi_max, target);
  if (parallel()) n_limited = static_cast<Index>(comm_->max(static_cast<Real>(n_limited)));
  if (n_limited > 0) return false;
  if (in_place) {
    // Owned rows only, as the general path's gather: q_out's ghosts keep their values.
    if (mesh_.n_owned == mesh_.n_local)
      Kokkos::deep_copy(exec_, q_out, target);
    else
      Kokkos::deep_copy(exec_, Kokkos::subview(q_out, std::make_pair(Index(0), mesh_.n_owned), Kokkos::ALL),
                        Kokkos::subview(target, std::make_pair(Index(0), mesh_.n_owned), Kokkos::ALL));
  }
  return true;
}

template <class E>
void TransportT<E>::stage(const ConstCellFieldIn<M>& q_base, const ConstCellFieldIn<M>& q_in, Real a, Real b, Real weight, Real dt,
                          const ConstScalarFieldIn<M>& U, const ExchangeHook& hook, const CellFieldIn<M>& q_out,
                          const CellFieldIn<M>& q_spare) {
  // q_in's ghosts are current (step() exchanges each stage's input); gradients are computed for
  // owned cells and exchanged, since the face values of owned/ghost faces read the ghost's.
  const bool composition = comp_.extent(0) > 0;
  const Real phi_min = 1e-9 * opt_.phi_max;
  if (composition) {
    // Composition reconstruction: the gradients of c, each cell's outflow share (ghost donors'
    // from their owners), and fluxes whose solids part is the upwind one.
    kernels::composition_of(exec_, mesh_.n_local, q_in, phi_min, comp_);
    kernels::cell_gradient(exec_, opt_.gradient, mv_, comp_, grad_, lsq_);
    kernels::outflow_share(exec_, mv_, U, dt, theta_);
    if (parallel()) {
      transport_detail::halo_exchange(halo_, grad_);
      transport_detail::halo_exchange(halo_, theta_);
    }
  } else if (opt_.limiter != kernels::Limiter::Upwind) {
    kernels::cell_gradient(exec_, opt_.gradient, mv_, q_in, grad_, lsq_);
    if (parallel()) transport_detail::halo_exchange(halo_, grad_);
  }
  kernels::boundary_flux(exec_, mv_, patch_of_, patch_kind_, patch_inflow_, U, q_in, F_);
  if (G_.extent(0) > 0) {
    Kokkos::deep_copy(exec_, G_, 0.0);
    if (hook) hook(q_in, G_);
  }
  const auto frac_flux = kernels::fraction_face_flux<M>(mv_, U, q_in, grad_, opt_.limiter);
  const auto comp_flux =
      kernels::composition_face_flux<M>(mv_, U, q_in, comp_, grad_, opt_.limiter, theta_, opt_.composition_share, phi_min);
  const auto upwind_flux = kernels::upwind_face_flux<M>(mv_, U, q_in);
  const bool upwind = !composition && opt_.limiter == kernels::Limiter::Upwind;
  // The fused pass first; the general path below when it is off, the classes do not fit its
  // registers, or the limiter has to act. Upwind fluxes are recomputed from both cells of a face
  // inside the pass; MUSCL ones (two divisions per face and class) are computed once per face
  // into F_ and the pass reads them.
  const Index nif = mesh_.n_interior_faces;
  auto interior_fluxes = [&] {
    if (composition)
      kernels::interior_flux_with(exec_, GF_LABEL("face_flux_interior_composition"), nif, comp_flux, F_);
    else if (upwind)
      kernels::interior_flux_with(exec_, GF_LABEL("face_flux_interior"), nif, upwind_flux, F_);
    else
      kernels::interior_flux_with(exec_, GF_LABEL("face_flux_interior"), nif, frac_flux, F_);
  };
  bool have_fluxes = false;
  if (opt_.fused && ncls_ <= kernels::kMaxFaceClasses) {
    bool done;
    if (upwind) {
      done = fused(upwind_flux, q_base, q_in, a, b, dt, U, q_out, q_spare);
    } else {
      interior_fluxes();
      have_fluxes = true;
      done = fused(kernels::StoredFaceFlux<M>{F_}, q_base, q_in, a, b, dt, U, q_out, q_spare);
    }
    if (done) {
      ++fused_stages_;
      last_sweeps_ = 1;
      add_boundary_outflow(weight, dt);
      return;
    }
    ++fused_fallbacks_;
  }
  if (!have_fluxes) interior_fluxes();
  Real min_beta = kernels::positivity_factors(exec_, mv_, q_in, U, F_, G_, dt, beta_);
  // Across ranks: the limiter's decisions (unit beta, sweep count, limited) are global, exactly
  // as on one rank (min and max are exact), and the factors a kernel reads at a ghost donor or
  // receiver are exchanged before they are read.
  if (parallel()) min_beta = comm_->min(min_beta);
  const bool unit_beta = min_beta >= 1.0;
  bool beta_fresh = !parallel();
  if (!unit_beta && !beta_fresh) {
    transport_detail::halo_exchange(halo_, beta_);
    beta_fresh = true;
  }
  int sweeps = 0;
  ScalarFieldIn<M> a_old = alpha_a_, a_new = alpha_b_;
  bool limited = !unit_beta;
  bool alpha_fresh = !parallel();
  for (; sweeps < opt_.max_limiter_sweeps; ++sweeps) {
    Real change = kernels::packing_sweep(exec_, mv_, q_in, U, F_, beta_, a_old, a_new, opt_.phi_max, dt, unit_beta,
                                         sweeps == 0);
    std::swap(a_old, a_new);
    alpha_fresh = !parallel();
    if (parallel()) change = comm_->max(change);
    if (change > 0) limited = true;
    // alpha changes below 1e-13 move at most that fraction of a step's inflow: far below the
    // guard's 1e-12 tolerance on sum f - phi_max, so round-off imbalances in full material do not
    // cascade through sweep after sweep.
    if (change <= 1e-13) break;
    if (parallel()) {  // the next sweep reads alpha at ghost receivers
      transport_detail::halo_exchange(halo_, a_old);
      alpha_fresh = true;
    }
  }
  last_sweeps_ = sweeps + 1;
  // Nothing limited anywhere (the usual case): the fluxes stand as computed.
  if (limited) {
    ++limited_stages_;
    if (!beta_fresh) transport_detail::halo_exchange(halo_, beta_);
    if (!alpha_fresh) transport_detail::halo_exchange(halo_, a_old);
    kernels::apply_flux_factors(exec_, mv_, U, beta_, a_old, F_);
  }
  add_boundary_outflow(weight, dt);
  kernels::gather_update(exec_, mv_, q_base, q_in, F_, G_, dt, a, b, q_out);
}

template <class E>
void TransportT<E>::step(const CellFieldIn<M>& q, const ConstScalarFieldIn<M>& U, Real dt, const ExchangeHook& hook,
                     bool ghosts_current) {
  if (!(dt > 0)) throw NumericalError("transport: time step must be > 0, got " + std::to_string(dt));
  // Each stage's input has current ghosts (the gather writes owned cells only).
  bool skip = ghosts_current;
  auto fresh = [&](const CellFieldIn<M>& v) {
    if (parallel() && !skip) transport_detail::halo_exchange(halo_, v);  // the first call is for q itself
    skip = false;
  };
  switch (opt_.rk_order) {
    case 1:
      fresh(q);
      stage(q, q, 0.0, 1.0, 1.0, dt, U, hook, q1_, q1_);
      Kokkos::deep_copy(exec_, q, q1_);
      break;
    case 2:
      fresh(q);
      stage(q, q, 0.0, 1.0, 0.5, dt, U, hook, q1_, q1_);
      fresh(q1_);
      // q is only read at cell c before being written there; the fused pass writes into beta_ (not
      // needed when it succeeds) and copies.
      stage(q, q1_, 0.5, 0.5, 0.5, dt, U, hook, q, beta_);
      break;
    default:
      fresh(q);
      stage(q, q, 0.0, 1.0, 1.0 / 6.0, dt, U, hook, q1_, q1_);
      fresh(q1_);
      stage(q, q1_, 0.75, 0.25, 1.0 / 6.0, dt, U, hook, q2_, q2_);
      fresh(q2_);
      stage(q, q2_, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, dt, U, hook, q, q1_);
      break;
  }
  ++steps_;
}

template <class E>
void TransportT<E>::visit(StateArchive& a) {
  auto t = outflow_;
  a.table("boundary_outflow", t, static_cast<std::size_t>(ncls_));
  if (!a.saving()) {
    if (t.size() != outflow_.size() || (!t.empty() && t[0].size() != static_cast<std::size_t>(ncls_)))
      throw Error("checkpoint: boundary outflow table does not match the mesh patches and classes");
    outflow_ = std::move(t);
  }
  a("steps", steps_);
  if (a.has("limited_stages"))
    a("limited_stages", limited_stages_);
  else
    limited_stages_ = 0;
}

template <class E>
typename TransportT<E>::Bounds TransportT<E>::check(const ConstCellFieldIn<M>& q, Real time, const std::string& field) const {
  const kernels::FieldCheck r = kernels::check_fractions(exec_, q, mv_.n_owned);
  // What the message needs of each finding: value, global cell, class, centroid. Across ranks
  // every rank combines all ranks' findings the same way (the 1-rank preference: lowest cell id on
  // ties), so all ranks stop together with the message of the rank that found the worst cell.
  struct Found {
    Real value;
    long cell;
    int cls;
    Real x[3];
  };
  auto found = [&](Real v, Index c, int k) {
    Found f{v, -1, k, {0, 0, 0}};
    if (c >= 0) {
      f.cell = parallel() ? dec_->cell_gid[c] : c;
      for (int d = 0; d < 3; ++d) f.x[d] = mesh_.cell_centroid_host(c, d);
    }
    return f;
  };
  Found bad = found(0, r.bad_cell, r.bad_class), lo = found(r.min_value, r.min_cell, r.min_class),
        hi = found(r.max_sum, r.max_cell, -1);
  if (parallel()) {
    std::vector<double> mine;
    for (const Found* f : {&bad, &lo, &hi}) {
      mine.insert(mine.end(), {f->value, static_cast<double>(f->cell), static_cast<double>(f->cls)});
      mine.insert(mine.end(), f->x, f->x + 3);
    }
    const std::vector<double> all = comm_->allgather(mine);
    auto get = [&](int rank, int which) {
      const double* p = &all[static_cast<std::size_t>(rank) * mine.size() + static_cast<std::size_t>(which) * 6];
      return Found{p[0], static_cast<long>(p[1]), static_cast<int>(p[2]), {p[3], p[4], p[5]}};
    };
    for (int rk = 0; rk < comm_->size(); ++rk) {
      const Found b = get(rk, 0), l = get(rk, 1), h = get(rk, 2);
      if (b.cell >= 0 && (bad.cell < 0 || b.cell < bad.cell)) bad = b;
      if (l.cell >= 0 && (lo.cell < 0 || l.value < lo.value || (l.value == lo.value && l.cell < lo.cell))) lo = l;
      if (h.cell >= 0 && (hi.cell < 0 || h.value > hi.value || (h.value == hi.value && h.cell < hi.cell))) hi = h;
    }
  }
  auto where = [&](const Found& f, int k) {
    std::ostringstream os;
    os << field << "[class " << k << "] in cell " << f.cell << " at (" << f.x[0] << ", " << f.x[1] << ", " << f.x[2]
       << ") m, t = " << time << " s";
    return os.str();
  };
  const Real tol = 1e-12;
  if (bad.cell >= 0) throw NumericalError("non-finite value (NaN/Inf) of " + where(bad, bad.cls));
  if (lo.value < -tol) {
    std::ostringstream os;
    os << "negative fraction " << lo.value << " of " << where(lo, lo.cls);
    throw NumericalError(os.str());
  }
  if (hi.value > opt_.phi_max + tol) {
    std::ostringstream os;
    os << "overfull cell: sum of fractions " << hi.value << " > phi_max = " << opt_.phi_max << " for " << where(hi, -1);
    throw NumericalError(os.str());
  }
  return Bounds{lo.value, hi.value};
}

template <class E>
std::vector<double> TransportT<E>::class_volumes(const ConstCellFieldIn<M>& q) const {
  std::vector<double> v(ncls_, 0.0);
  auto vol = mv_.cell_volume;
  for (int k = 0; k < ncls_; ++k) {
    CompensatedSum s;
    Kokkos::parallel_reduce(
        GF_LABEL("class_volume"), Kokkos::RangePolicy<E>(exec_, 0, mv_.n_owned),
        KOKKOS_LAMBDA(const Index c, CompensatedSum& acc) { acc.add(q(c, k) * vol(c)); }, NeumaierSum<>(s));
    v[k] = s.value();
  }
  // Across ranks: the per-rank compensated sums added in rank order (reproducible for a rank
  // count; equal to the 1-rank sum to a few roundings, whatever the cell count).
  if (parallel()) v = comm_->sum_ordered(v);
  return v;
}

#define GRANFLOW_TRANSPORT_INSTANTIATE(S) template class TransportT<S>;
GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_TRANSPORT_INSTANTIATE)
#undef GRANFLOW_TRANSPORT_INSTANTIATE

}  // namespace granflow
