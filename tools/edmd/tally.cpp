// GRANVIB EDMD: the averaging window's ledger, blocks, bins and samples (tally.h).
#include "tally.h"

#include "tail.h"

#include <stdexcept>

namespace granvib::edmd {

void Tally::setup(const Scene &s, const Window &w)
{
  dr_ = s.dr;
  dz_ = s.dz;
  attribute_particles_ = s.attribution == "particles";
  nr_ = std::max(1, int(std::ceil(s.radius / s.dr - 1e-12)));
  nzb_ = std::max(1, int(std::ceil(s.zmax / s.dz - 1e-12)));
  const size_t nb = size_t(nr_) * size_t(nzb_);
  bin_s_.assign(nb, BinSample{0.0, {0.0, 0.0, 0.0}});
  bin_d_.assign(nb, BinPP{0.0, 0.0});
  t0_ = w.start;
  len_ = w.end - w.start;
  blk_par_.assign(size_t(w.blocks), 0.0);
  blk_perp_.assign(size_t(w.blocks), 0.0);
  blk_pw_.assign(size_t(w.blocks), 0.0);
  blk_pb_.assign(size_t(w.blocks), 0.0);
}

void Tally::sample(const Particle *p, int n, double t, const Fall &fall, bool slides,
                   const Tails *tails)
{
  const double g = fall.g;    // (a local: the loop's stores cannot alias it)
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
    const int iz = int(std::floor(a.z / dz_));
    if (iz < 0 || iz >= nzb_) continue;
    const int ir = std::min(nr_ - 1, int(std::sqrt(a.x * a.x + a.y * a.y) / dr_));
    BinSample &s = bin_s_[bin_index(ir, iz)];
    s.n += 1.0;
    s.v2[0] += a.vx * a.vx;
    s.v2[1] += a.vy * a.vy;
    s.v2[2] += a.vz * a.vz;
  }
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

void Tally::check_bins_flushed() const
{
  if (bin_pend_n_ != 0)
    throw std::logic_error("granvib-edmd: profile bins read with updates pending (a reader called "
                           "inside run_until, not from poll)");
}

namespace {
void block_ratio(const std::vector<double> &num, const std::vector<double> &den, double *mean,
                 double *err)
{
  const size_t nb = num.size();
  std::vector<double> r;
  for (size_t k = 0; k < nb; ++k)
    if (den[k] != 0.0) r.push_back(-num[k] / den[k]);
  if (r.size() < 2) {
    *mean = r.empty() ? 0.0 : r[0];
    *err = 0.0;
    return;
  }
  double m = 0;
  for (double x : r) m += x;
  m /= double(r.size());
  double v = 0;
  for (double x : r) v += (x - m) * (x - m);
  v /= double(r.size() - 1);
  *mean = m;
  *err = std::sqrt(v / double(r.size()));
}
}    // namespace

Results Tally::results(double T, bool started, const Energies &e1, size_t n) const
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
  if (T > 0) {
    R.P_b = spb / T;
    R.D_pp = (spar + sperp) / T;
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
  }
  R.beta = spar != 0.0 ? -sperp / spar : 0.0;
  R.beta_wall = spb != 0.0 ? -spw / spb : 0.0;
  double m;
  block_ratio(blk_perp_, blk_par_, &m, &R.beta_err);
  block_ratio(blk_pw_, blk_pb_, &m, &R.beta_wall_err);
  // balances: sum of collision energy changes = Delta K + Delta Phi
  R.par_residual_abs = (spar + spb) - (R.delta_K_par + R.delta_Phi);
  R.perp_residual_abs = (sperp + spw) - R.delta_K_perp;
  const double np = std::fabs(spar) + std::fabs(spb) + std::fabs(R.delta_K_par) +
                    std::fabs(R.delta_Phi);
  const double nq = std::fabs(sperp) + std::fabs(spw) + std::fabs(R.delta_K_perp);
  R.par_residual = np > 0 ? R.par_residual_abs / np : 0.0;
  R.perp_residual = nq > 0 ? R.perp_residual_abs / nq : 0.0;
  const double ns = double(nsamples_) * double(n);
  for (int a = 0; a < 3; ++a) R.T[a] = ns > 0 ? tsum_[a] / ns : 0.0;
  R.samples = nsamples_;
  return R;
}

}    // namespace granvib::edmd
