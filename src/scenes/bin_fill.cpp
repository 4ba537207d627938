// SPDX-License-Identifier: BSD-3-Clause
// The bin's fill: the radial composition profile, its exponent fitted to the case's mean
// composition, and the cells it fills.
#include "scenes/bin_discharge_scene.hpp"

namespace granflow::bin_scene {

// Weighted packed fill sum_c w(c) phi(c) / phi_max (kernels stay out of member functions).
double weighted_fill(const ConstCellField& q, const ConstScalarField& w, Real phi_max, Index n) {
  const Index nk = static_cast<Index>(q.extent(1));
  CompensatedSum s;
  Kokkos::parallel_reduce(
      GF_LABEL("bin_weighted_fill"), CellPolicy(0, n),
      KOKKOS_LAMBDA(const Index c, CompensatedSum& a) {
        Real phi = 0;
        for (Index k = 0; k < nk; ++k) phi += q(c, k);
        a.add(w(c) * phi / phi_max);
      },
      NeumaierSum<>(s));
  return s.value();
}

// The fill's radial composition, fitted on rank 0 to the mean and broadcast.
void BinDischargeScene::read_and_fit_fill(const CaseNode& fnode, int nk) {
  const Comm& comm = Comm::world();
  read_fill(fnode, nk);
  run_on_root(comm, [&] {
    geo_.sector = mesh_->total_volume() / (kPi * geo_.R * geo_.R * geo_.H);
    fit_fill(fnode);
  });
  {
    std::vector<double> v{geo_.sector, fill_.exponent};
    v.insert(v.end(), fill_mean_.begin(), fill_mean_.end());
    comm.bcast(v);
    geo_.sector = v[0];
    fill_.exponent = v[1];
    fill_mean_.assign(v.begin() + 2, v.end());
  }
}

void BinDischargeScene::read_fill(const CaseNode& f, int nk) {
  fill_.level = f.number("level_m", geo_.H, Range{0.0, geo_.H, true, false});
  auto comp = [&](const std::string& key, const std::vector<double>* def) {
    std::vector<double> v = def ? f.numbers(key, *def, Range::unit(), nk, nk) : f.numbers(key, Range::unit(), nk, nk);
    double s = 0;
    for (double x : v) s += x;
    if (std::fabs(s - 1.0) > 1e-6) {
      std::ostringstream os;
      os << "mass fractions must sum to 1 (one per class), they sum to " << s;
      f.fail(key, os.str());
    }
    return v;
  };
  fill_.axis = comp("axis", nullptr);
  fill_.wall = comp("wall", nullptr);
  fill_.axis_top = comp("axis_top", &fill_.axis);
  fill_.wall_top = comp("wall_top", &fill_.wall);
  if (f.has("mean")) {
    fill_.mean = comp("mean", nullptr);
    // Fit on the class with the largest axis-wall contrast; the others must follow.
    double best = -1;
    for (int k = 0; k < nk; ++k) {
      const double d = std::fabs(fill_.axis[k] - fill_.wall[k]) + std::fabs(fill_.axis_top[k] - fill_.wall_top[k]);
      if (d > best) {
        best = d;
        fill_.fit_class = k;
      }
    }
    if (best <= 0) f.fail("mean", "axis and wall compositions are equal, so there is no profile to fit");
  } else {
    fill_.exponent = f.number("exponent", 2.0, Range::positive());
  }
}



// The profile exponent fitted to the requested mean (or the given exponent's mean) on the whole mesh.
void BinDischargeScene::fit_fill(const CaseNode& f) {
  if (!fill_.mean.empty())
    fit_exponent(f);
  else
    fill_mean_ = mean_composition_for(fill_.exponent);
}

std::vector<double> BinDischargeScene::composition(double r, double z, double n) const {
  std::vector<double> c(classes_.size());
  composition_from_g(1.0 - std::pow(std::min(1.0, r / geo_.R), n), z, c.data());
  return c;
}



// The profile at height z for the radial factor g = 1 - (r/R)^n, into c[0..classes).
void BinDischargeScene::composition_from_g(double g, double z, double* c) const {
  const int nk = static_cast<int>(classes_.size());
  const double a = std::clamp(z / fill_.level, 0.0, 1.0);
  for (int k = 0; k < nk; ++k) {
    const double ax = (1 - a) * fill_.axis[k] + a * fill_.axis_top[k];
    const double wl = (1 - a) * fill_.wall[k] + a * fill_.wall_top[k];
    c[k] = wl + (ax - wl) * g;
  }
}

const BinDischargeScene::FillCells& BinDischargeScene::fill_cells() const {
  if (fill_cells_built_) return fill_cells_;
  std::unordered_map<std::uint64_t, int> seen;
  for (Index c = 0; c < mesh_->n_owned; ++c) {
    const double zc = mesh_->cell_centroid_host(c, 2);
    if (zc > fill_.level) continue;
    const double r = radius(c);
    std::uint64_t bits;
    std::memcpy(&bits, &r, sizeof bits);
    const auto it = seen.emplace(bits, static_cast<int>(fill_cells_.r_unique.size()));
    if (it.second) fill_cells_.r_unique.push_back(r);
    fill_cells_.r_index.push_back(it.first->second);
    fill_cells_.z.push_back(zc);
    fill_cells_.v.push_back(mesh_->cell_volume_host(c));
  }
  fill_cells_built_ = true;
  return fill_cells_;
}

std::vector<double> BinDischargeScene::mean_composition_for(double n) const {
  const int nk = static_cast<int>(classes_.size());
  const FillCells& fc = fill_cells();
  std::vector<double> g(fc.r_unique.size());
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = 1.0 - std::pow(std::min(1.0, fc.r_unique[i] / geo_.R), n);
  std::vector<double> s(nk, 0.0), cc(nk);
  double w = 0;
  for (std::size_t i = 0; i < fc.z.size(); ++i) {
    composition_from_g(g[fc.r_index[i]], fc.z[i], cc.data());
    const double v = fc.v[i];
    for (int k = 0; k < nk; ++k) s[k] += v * cc[k];
    w += v;
  }
  for (auto& x : s) x /= std::max(w, 1e-300);
  return s;
}

void BinDischargeScene::fit_exponent(const CaseNode& f) {
  const int k = fill_.fit_class;
  const double target = fill_.mean[k];
  double lo = std::log(1e-3), hi = std::log(1e4);
  auto val = [&](double ln) { return mean_composition_for(std::exp(ln))[k]; };
  const double vlo = val(lo), vhi = val(hi);
  if ((target - vlo) * (target - vhi) > 0) {
    std::ostringstream os;
    os << "mean fraction " << target << " of class " << classes_[k].name
       << " cannot be reached by the radial profile between wall and axis compositions (reachable: " << vlo << " to "
       << vhi << ")";
    f.fail("mean", os.str());
  }
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    // Converged to adjacent doubles: every further pass would leave exp(0.5 (lo + hi)) = exp(mid)
    // (it moves lo or hi onto mid at most), so stopping here gives the same exponent bit for bit.
    if (mid == lo || mid == hi) break;
    if ((val(mid) - target) * (vlo - target) > 0)
      lo = mid;
    else
      hi = mid;
  }
  fill_.exponent = std::exp(0.5 * (lo + hi));
  fill_mean_ = mean_composition_for(fill_.exponent);
  for (std::size_t j = 0; j < fill_mean_.size(); ++j)
    if (std::fabs(fill_mean_[j] - fill_.mean[j]) > 1e-3) {
      std::ostringstream os;
      os << "fitting class " << classes_[k].name << " gives a mean of " << fill_mean_[j] << " for class "
         << classes_[j].name << ", not the requested " << fill_.mean[j]
         << "; the mean must lie between the axis and wall compositions in the same proportion for every class";
      f.fail("mean", os.str());
    }
}



// Fills cells below the fill level with packed material of the profile's composition; returns
// the achieved mean of the fitted class (mass-weighted over the filled material).
double BinDischargeScene::set_fill(const CellField& q) {
  const int nk = static_cast<int>(classes_.size());
  auto h = Kokkos::create_mirror_view(q);
  std::vector<CompensatedSum> acc(nk + 1);  // per class, then the volume
  for (Index c = 0; c < mesh_->n_local; ++c) {
    const double zc = mesh_->cell_centroid_host(c, 2);
    for (int k = 0; k < nk; ++k) h(c, k) = 0.0;
    if (zc > fill_.level) continue;
    const auto cc = composition(radius(c), zc, fill_.exponent);
    for (int k = 0; k < nk; ++k) {
      h(c, k) = phi_flow_ * cc[k];
      if (c < mesh_->n_owned) acc[k].add(mesh_->cell_volume_host(c) * cc[k]);
    }
    if (c < mesh_->n_owned) acc[nk].add(mesh_->cell_volume_host(c));
  }
  Kokkos::deep_copy(q, h);
  std::vector<double> s(nk + 1);
  for (int k = 0; k <= nk; ++k) s[k] = acc[k].value();
  s = Comm::world().sum_ordered(s);
  const double w = s.back();
  s.pop_back();
  for (auto& x : s) x /= w;
  fill_mean_ = s;
  return fill_.fit_class >= 0 ? s[fill_.fit_class] : s[0];
}

}  // namespace granflow::bin_scene
