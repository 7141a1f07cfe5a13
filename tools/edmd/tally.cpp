// GRANVIB EDMD: the averaging window's ledger, blocks, bins and samples (tally.h).
#include "tally.h"

#include "tail.h"

#include <cstdio>
#include <stdexcept>

namespace granvib::edmd {

void Tally::setup(const Scene &s, const Window &w)
{
  dr_ = s.dr;
  dz_ = s.dz;
  attribute_particles_ = s.attribution == "particles";
  wall_.setup(s);
  nr_ = std::max(1, int(std::ceil(wall_.extent() / s.dr - 1e-12)));
  nzb_ = std::max(1, int(std::ceil(s.zmax / s.dz - 1e-12)));
  nbins_ = size_t(nr_) * size_t(nzb_);
  const size_t nk = size_t(std::max<long long>(1, w.blocks));
  // the per-block maps: refused beyond 4 GB (a typo in [run] blocks or [bins])
  const double bytes = double(nbins_) * double(nk) * double(sizeof(BinSample) + sizeof(BinPP));
  if (bytes > 4294967296.0)
    throw SceneError(s.source + ": [run] blocks = " + std::to_string(nk) + " with " +
                     std::to_string(nr_) + " x " + std::to_string(nzb_) +
                     " (r, z) bins needs " + std::to_string(bytes / 1073741824.0) +
                     " GB for the per-block maps (at most 4): fewer [run] blocks, or larger "
                     "[bins] dr, dz");
  bin_s_.assign(nbins_, BinSample{0.0, {0.0, 0.0, 0.0}});
  bin_d_.assign(nbins_, BinPP{0.0, 0.0});
  snap_s_.assign(nbins_ * nk, BinSample{0.0, {0.0, 0.0, 0.0}});
  snap_d_.assign(nbins_ * nk, BinPP{0.0, 0.0});
  cur_block_ = 0;
  t0_ = w.start;
  len_ = w.end - w.start;
  blk_.assign(nk, Block{});
  extra_ = s.rough() || s.polydisperse() || !s.species.empty();
  species_ = !s.species.empty();
  rough_boundary_ = (s.wall_contact().rough() && !s.periodic()) || s.base_contact().rough();
  ns_ = s.n_species();
  bin_x_.assign(extra_ ? nbins_ : 0, BinExtra{});
  snap_x_.assign(extra_ ? nbins_ * nk : 0, BinExtra{});
  sp_blk_.assign(species_ ? nk * size_t(ns_) : 0, SpeciesBlock{});
  sp_bin_.assign(species_ ? nk * size_t(ns_) * size_t(nzb_) : 0, SpeciesBin{});
  sp_count_.assign(size_t(ns_), 0.0);
  for (int k = 0; k < ns_; ++k)
    sp_count_[size_t(k)] = s.species.empty() ? double(s.particles) : double(s.species[size_t(k)].count);
}

void Tally::sample_extra(const Particle *p, const Extra *x, const Kind *kinds, int n, double t,
                         const Fall &fall, bool slides, const Tails *tails)
{
  const double g = fall.g;
  const int k = block_of(t);
  if (k != cur_block_) enter_block(k);
  BinSample *row = bin_s_.data();
  BinExtra *rowx = bin_x_.data();
  double bv[3] = {0.0, 0.0, 0.0}, br = 0.0;
  for (int i = 0; i < n; ++i) {
    const Motion a = !slides                         ? motion_at(p[i], t, g)
                     : tails && in_tail(p[i]) ? tails->motion(i, p[i], t, fall)
                                              : motion_of(p[i], t, fall);
    const Extra &e = x[i];
    const Kind &kd = kinds[e.species];
    const double m = kd.m;
    const double v2[3] = {m * a.vx * a.vx, m * a.vy * a.vy, m * a.vz * a.vz};
    const double rot = kd.I * (e.wx * e.wx + e.wy * e.wy + e.wz * e.wz);
    const double vol = 8.0 * kd.r * kd.r * kd.r;    // in units of a unit sphere's volume
    for (int c = 0; c < 3; ++c) tsum_[c] += v2[c], bv[c] += v2[c];
    rsum_ += rot;
    br += rot;
    const int iz = int(std::floor(a.z / dz_));
    if (species_) {
      SpeciesBlock &sb = sp_blk_[size_t(k * ns_ + e.species)];
      sb.n += 1.0;
      for (int c = 0; c < 3; ++c) sb.v2[c] += v2[c];
      sb.rot += rot;
      if (iz >= 0 && iz < nzb_) {
        SpeciesBin &zb =
            sp_bin_[(size_t(k) * size_t(ns_) + size_t(e.species)) * size_t(nzb_) + size_t(iz)];
        zb.n += 1.0;
        zb.vol += vol;
        for (int c = 0; c < 3; ++c) zb.v2[c] += v2[c];
        zb.rot += rot;
      }
    }
    if (iz < 0 || iz >= nzb_) continue;
    const int ir = std::min(nr_ - 1, int(wall_.lateral(a.x, a.y) / dr_));
    const size_t bi = bin_index(ir, iz);
    BinSample &s = row[bi];
    s.n += 1.0;
    for (int c = 0; c < 3; ++c) s.v2[c] += v2[c];
    rowx[bi].vol += vol;
    rowx[bi].rot += rot;
  }
  Block &b = blk_[size_t(k)];
  for (int c = 0; c < 3; ++c) b.v2[c] += bv[c];
  b.rot += br;
  b.samples += 1.0;
  ++nsamples_;
}

Tally::BinExtra Tally::bin_extra(int k, size_t b) const
{
  if (!extra_ || k > cur_block_) return BinExtra{};
  const BinExtra &e = k < cur_block_ ? snap_x_[size_t(k + 1) * nbins_ + b] : bin_x_[b];
  const BinExtra &s = snap_x_[size_t(k) * nbins_ + b];
  return BinExtra{e.vol - s.vol, e.rot - s.rot};
}

void Tally::sample(const Particle *p, int n, double t, const Fall &fall, bool slides,
                   const Tails *tails)
{
  const double g = fall.g;    // (a local: the loop's stores cannot alias it)
  const int k = block_of(t);
  if (k != cur_block_) enter_block(k);
  BinSample *row = bin_s_.data();
  double bv[3] = {0.0, 0.0, 0.0};    // the block's sums
  constexpr int kAhead = 16;    // records ahead: the sweep streams them from memory at large N
  for (int i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch(&p[size_t(i + kAhead)]);
    // without copying the whole particle
    const Motion a = !slides                         ? motion_at(p[i], t, g)
                     : tails && in_tail(p[i]) ? tails->motion(i, p[i], t, fall)
                                              : motion_of(p[i], t, fall);
    tsum_[0] += a.vx * a.vx;
    tsum_[1] += a.vy * a.vy;
    tsum_[2] += a.vz * a.vz;
    bv[0] += a.vx * a.vx;
    bv[1] += a.vy * a.vy;
    bv[2] += a.vz * a.vz;
    const int iz = int(std::floor(a.z / dz_));
    if (iz < 0 || iz >= nzb_) continue;
    const int ir = std::min(nr_ - 1, int(wall_.lateral(a.x, a.y) / dr_));
    BinSample &s = row[bin_index(ir, iz)];
    s.n += 1.0;
    s.v2[0] += a.vx * a.vx;
    s.v2[1] += a.vy * a.vy;
    s.v2[2] += a.vz * a.vz;
  }
  Block &b = blk_[size_t(k)];
  for (int c = 0; c < 3; ++c) b.v2[c] += bv[c];
  b.samples += 1.0;
  ++nsamples_;
}

void Tally::flush_bins()
{
  for (int k = 0; k < bin_pend_n_; ++k) {
    BinPP &d = bin_d_[bin_pend_[k].b];
    d.par += bin_pend_[k].par;
    d.perp += bin_pend_[k].perp;
  }
  bin_pend_n_ = 0;
}

__attribute__((noinline)) void Tally::enter_block(int k)
{
  if (k <= cur_block_) return;    // (bookings come in time order)
  flush_bins();                   // the updates of the blocks before
  for (int j = cur_block_ + 1; j <= k; ++j) {
    std::copy(bin_s_.begin(), bin_s_.end(), snap_s_.begin() + std::ptrdiff_t(size_t(j) * nbins_));
    std::copy(bin_d_.begin(), bin_d_.end(), snap_d_.begin() + std::ptrdiff_t(size_t(j) * nbins_));
    if (extra_)
      std::copy(bin_x_.begin(), bin_x_.end(), snap_x_.begin() + std::ptrdiff_t(size_t(j) * nbins_));
  }
  cur_block_ = k;
}

Tally::BinSample Tally::bin_sample(int k, size_t b) const
{
  BinSample r{0.0, {0.0, 0.0, 0.0}};
  if (k > cur_block_) return r;
  const BinSample &e = k < cur_block_ ? snap_s_[size_t(k + 1) * nbins_ + b] : bin_s_[b];
  const BinSample &s = snap_s_[size_t(k) * nbins_ + b];
  r.n = e.n - s.n;
  for (int a = 0; a < 3; ++a) r.v2[a] = e.v2[a] - s.v2[a];
  return r;
}

Tally::BinPP Tally::bin_pp_sums(int k, size_t b) const
{
  if (k > cur_block_) return BinPP{0.0, 0.0};
  const BinPP &e = k < cur_block_ ? snap_d_[size_t(k + 1) * nbins_ + b] : bin_d_[b];
  const BinPP &s = snap_d_[size_t(k) * nbins_ + b];
  return BinPP{e.par - s.par, e.perp - s.perp};
}

void Tally::check_bins_flushed() const
{
  if (bin_pend_n_ != 0)
    throw std::logic_error("granvib-edmd: profile bins read with updates pending (a reader called "
                           "inside run_until, not from poll)");
}

double block_ratio(const std::vector<double> &x, const std::vector<double> &y)
{
  const size_t B = std::min(x.size(), y.size());
  double X = 0.0, Y = 0.0;
  size_t seen = 0;    // blocks with y_k != 0 (a bin visited in one block has no spread to show)
  for (size_t k = 0; k < B; ++k) X += x[k], Y += y[k], seen += y[k] != 0.0;
  if (B < 2 || Y == 0.0 || seen < 2) return kNaN;
  const double q = X / Y;
  double v = 0.0;
  for (size_t k = 0; k < B; ++k) {
    const double e = x[k] - q * y[k];
    v += e * e;
  }
  return std::sqrt(v / (double(B) * double(B - 1))) / std::fabs(Y / double(B));
}

int Tally::blocks_covered(double T) const
{
  const int nb = int(blk_.size());
  if (!(T > 0.0)) return 0;
  if (T >= len_) return nb;
  return std::clamp(int(std::ceil(T / len_ * nb)), 0, nb);
}

std::vector<double> Tally::block_lengths(double T) const
{
  const int nb = int(blk_.size()), B = blocks_covered(T);
  std::vector<double> y(static_cast<size_t>(B));
  for (int k = 0; k < B; ++k) {
    const double a = len_ * k / nb, b = len_ * (k + 1) / nb;
    y[size_t(k)] = std::max(0.0, std::min(T, b) - a);
  }
  return y;
}

Results Tally::results(double T, bool started, const Energies &e1, size_t n, double g,
                       double mass) const
{
  Results R;
  R.time = T;
  R.n_pp = led.n_pp;
  R.n_wall = led.n_wall;
  R.n_base = led.n_base;
  R.n_cell = led.n_cell;
  R.n_stale = led.n_stale;
  R.n_tc_pp = led.n_tc_pp;
  R.n_tc_wall = led.n_tc_wall;
  R.n_tc_base = led.n_tc_base;
  R.n_slide = led.n_slide;
  R.n_tail = led.n_tail;
  R.n_pushed = led.n_pushed;
  R.n_ride = led.n_ride;
  const double spar = led.pp_par.value(), sperp = led.pp_perp.value();
  const double spw = led.pw.value(), spb = led.pb.value();
  const double srot = led.pp_rot.value();
  const double wpar = led.pw_par.value(), wrot = led.pw_rot.value();
  const double bperp = led.pb_perp.value(), brot = led.pb_rot.value();
  const double wperp = spw - wpar - wrot, bpar = spb - bperp - brot;
  const double spp = spar + sperp + srot;
  if (T > 0) {
    R.P_b_par = bpar / T;
    R.P_b_perp = bperp / T;
    R.P_b_rot = brot / T;
    R.D_pw_par = wpar / T;
    R.D_pw_perp = wperp / T;
    R.D_pw_rot = wrot / T;
    R.D_pp_rot = srot / T;
  }
  R.rot_share = spp != 0.0 ? srot / spp : 0.0;
  if (T > 0) {
    R.P_b = spb / T;
    R.D_pp = spp / T;
    R.D_pp_par = spar / T;
    R.D_pp_perp = sperp / T;
    R.D_pw = spw / T;
    R.D_pw_pushed = led.pw_pushed.value() / T;
    R.base_force_mean = led.base_impulse.value() / T;
  }
  if (started) {
    R.delta_Phi = e1.Phi - e_start.Phi;
    R.delta_K_par = e1.K_par - e_start.K_par;
    R.delta_K_perp = e1.K_perp - e_start.K_perp;
    R.delta_K_rot = e1.K_rot - e_start.K_rot;
  }
  R.beta = spar != 0.0 ? -sperp / spar : 0.0;
  R.beta_wall = spb != 0.0 ? -spw / spb : 0.0;
  // the errors from the covered blocks' sums
  const int B = blocks_covered(T);
  const std::vector<double> len = block_lengths(T);
  const auto col = [&](auto f) {
    std::vector<double> v(static_cast<size_t>(B));
    for (int k = 0; k < B; ++k) v[size_t(k)] = f(blk_[size_t(k)]);
    return v;
  };
  const std::vector<double> par = col([](const Block &b) { return b.par; });
  const std::vector<double> perp = col([](const Block &b) { return b.perp; });
  const std::vector<double> pb = col([](const Block &b) { return b.pb; });
  R.P_b_err = block_ratio(pb, len);
  const std::vector<double> rotc = col([](const Block &b) { return b.pp_rot; });
  const std::vector<double> ppc = col([](const Block &b) { return b.par + b.perp + b.pp_rot; });
  R.D_pp_err = block_ratio(ppc, len);
  R.D_pp_rot_err = block_ratio(rotc, len);
  R.rot_share_err = block_ratio(rotc, ppc);
  R.D_pp_par_err = block_ratio(par, len);
  R.D_pp_perp_err = block_ratio(perp, len);
  R.D_pw_err = block_ratio(col([](const Block &b) { return b.pw; }), len);
  R.base_force_err = block_ratio(col([](const Block &b) { return b.impulse; }), len);
  R.beta_err = block_ratio(perp, par);    // (-x / y has the error of x / y)
  R.beta_wall_err = block_ratio(col([](const Block &b) { return b.pw; }), pb);
  const std::vector<double> nsk = col([&](const Block &b) { return b.samples * double(n); });
  for (int a = 0; a < 3; ++a)
    R.T_err[a] = block_ratio(col([&](const Block &b) { return b.v2[a]; }), nsk);
  R.T_rot_err = block_ratio(col([](const Block &b) { return b.rot / 3.0; }), nsk);
  // what a steady bed's base carries: its weight, less what a rough wall's friction carries
  R.wall_force_z = T > 0 ? led.wall_impulse_z.value() / T : 0.0;
  R.base_force_expected = mass * g - R.wall_force_z;
  // balances: sum of collision energy changes = Delta K + Delta Phi (the smooth scene's sums
  // as they always were: its wall and base have no z and x, y parts)
  const bool parts = extra_;
  R.par_residual_abs = parts ? (spar + bpar + wpar) - (R.delta_K_par + R.delta_Phi)
                             : (spar + spb) - (R.delta_K_par + R.delta_Phi);
  R.perp_residual_abs = parts ? (sperp + wperp + bperp) - R.delta_K_perp
                              : (sperp + spw) - R.delta_K_perp;
  R.rot_residual_abs = (srot + wrot + brot) - R.delta_K_rot;
  const double np = parts ? std::fabs(spar) + std::fabs(bpar) + std::fabs(wpar) +
                                std::fabs(R.delta_K_par) + std::fabs(R.delta_Phi)
                          : std::fabs(spar) + std::fabs(spb) + std::fabs(R.delta_K_par) +
                                std::fabs(R.delta_Phi);
  const double nq = parts ? std::fabs(sperp) + std::fabs(wperp) + std::fabs(bperp) +
                                std::fabs(R.delta_K_perp)
                          : std::fabs(sperp) + std::fabs(spw) + std::fabs(R.delta_K_perp);
  const double nr = std::fabs(srot) + std::fabs(wrot) + std::fabs(brot) + std::fabs(R.delta_K_rot);
  R.par_residual = np > 0 ? R.par_residual_abs / np : 0.0;
  R.perp_residual = nq > 0 ? R.perp_residual_abs / nq : 0.0;
  R.rot_residual = nr > 0 ? R.rot_residual_abs / nr : 0.0;
  const double ns = double(nsamples_) * double(n);
  for (int a = 0; a < 3; ++a) R.T[a] = ns > 0 ? tsum_[a] / ns : 0.0;
  R.T_rot = ns > 0 ? rsum_ / 3.0 / ns : 0.0;
  R.rough_boundary = rough_boundary_;
  if (species_) {
    R.species.resize(size_t(ns_));
    for (int s = 0; s < ns_; ++s) {
      Results::Species &q = R.species[size_t(s)];
      q.N = sp_count_[size_t(s)];
      const auto scol = [&](auto f) {
        std::vector<double> v(static_cast<size_t>(B));
        for (int k = 0; k < B; ++k) v[size_t(k)] = f(sp_blk_[size_t(k * ns_ + s)]);
        return v;
      };
      const std::vector<double> cnt = scol([](const SpeciesBlock &b) { return b.n; });
      double nsum = 0.0;
      for (const double c : cnt) nsum += c;
      for (int a = 0; a < 4; ++a) {
        const auto val = [a](const SpeciesBlock &b) { return a < 3 ? b.v2[a] : b.rot / 3.0; };
        const std::vector<double> x = scol(val);
        double xs = 0.0;
        for (const double v : x) xs += v;
        q.T[a] = nsum > 0 ? xs / nsum : 0.0;
        q.T_err[a] = block_ratio(x, cnt);
      }
      double pb = 0, pw = 0, pp = 0;
      for (int k = 0; k < B; ++k) {
        const SpeciesBlock &b = sp_blk_[size_t(k * ns_ + s)];
        pb += b.pb, pw += b.pw, pp += b.pp;
      }
      if (T > 0) q.P_b = pb / T, q.D_pw = pw / T, q.D_pp = pp / T;
    }
  }
  R.samples = nsamples_;
  R.wall = wall_.has_wall();
  if (!R.wall) R.beta_wall = R.beta_wall_err = kNaN;    // (no wall: undefined)
  R.steady = steadiness(R);
  return R;
}

Steadiness steadiness(const Results &R)
{
  Steadiness s;
  char b[200];
  const double input = R.P_b * R.time;
  if (input != 0.0 && std::isfinite(input)) {
    s.energy_drift = (R.delta_Phi + R.delta_K_par + R.delta_K_perp + R.delta_K_rot) / input;
    if (!(std::fabs(s.energy_drift) <= Steadiness::kEnergyDriftMax)) {
      std::snprintf(b, sizeof b,
                    "energy_drift = %.3g: the stored energy changed by more than %g of the base's "
                    "input",
                    s.energy_drift, Steadiness::kEnergyDriftMax);
      s.reasons.push_back(b);
    }
  }
  // (a missing error counts as 0: the floor 0.01 |beta| keeps the gap defined)
  const auto or0 = [](double e) { return std::isfinite(e) ? e : 0.0; };
  const double scale = std::max(std::hypot(or0(R.beta_err), or0(R.beta_wall_err)),
                                0.01 * std::fabs(R.beta));
  // (with friction at the wall or base, beta_wall differs from beta by construction)
  if (R.wall && !R.rough_boundary && std::isfinite(R.beta) && std::isfinite(R.beta_wall) &&
      scale > 0.0) {
    s.beta_gap = (R.beta - R.beta_wall) / scale;
    if (!(std::fabs(s.beta_gap) <= Steadiness::kBetaGapMax)) {
      std::snprintf(b, sizeof b, "beta_gap = %.3g: beta and beta_wall differ by more than %g sigma",
                    s.beta_gap, Steadiness::kBetaGapMax);
      s.reasons.push_back(b);
    }
  }
  if (R.base_force_expected != 0.0 && std::isfinite(R.base_force_mean)) {
    s.force_gap = R.base_force_mean / R.base_force_expected - 1.0;
    if (!(std::fabs(s.force_gap) <= Steadiness::kForceGapMax)) {
      std::snprintf(b, sizeof b,
                    "force_gap = %.3g: the mean base force differs from N m g by more than %g",
                    s.force_gap, Steadiness::kForceGapMax);
      s.reasons.push_back(b);
    }
  }
  s.steady = s.reasons.empty();
  return s;
}

}    // namespace granvib::edmd
