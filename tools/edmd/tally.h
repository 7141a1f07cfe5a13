// GRANVIB EDMD: what the averaging window collects: the energy ledger (compensated sums of every
// collision's energy change, with event counts), the blocks for statistical errors, the (r, z)
// profile bins and the samples of the particles' velocities; and the results derived from them.
//
// Every sum the outputs report is also kept per block of the averaging window (whole base
// periods, Scene::window): the rates' energy changes, the base impulse, the samples and their
// v_a^2 sums, and the bins, so that every reported ratio q = X / Y has its error from the block
// sums (block_ratio, the output contract's estimator). The bins hold the window's running sums
// (the profiles' values, summed in event order) and, block-major, a copy of them at the start of
// each block (taken when the first booking of a block arrives: no cost per booking), so that a
// block's bin sums are the difference of two copies.
#ifndef GRANVIB_EDMD_TALLY_H
#define GRANVIB_EDMD_TALLY_H

#include "boundary.h"
#include "granvib_physics.h"
#include "records.h"
#include "scene.h"
#include "slide.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace granvib::edmd {

class Tails;

struct Ledger {
  KSum pp_par, pp_perp, pw, pb, base_impulse;
  uint64_t n_pp = 0, n_wall = 0, n_base = 0, n_cell = 0, n_stale = 0;
  uint64_t n_tc_pp = 0, n_tc_wall = 0, n_tc_base = 0;    // collisions the TC model made elastic
  uint64_t n_slide = 0;    // wall hits that started sliding
  uint64_t n_ride = 0;     // base hits that started riding
  uint64_t n_tail = 0;     // wall hits followed inside the predictions (tail.h), not events
  // wall hits at the instant of the particle's pair collision (pushed into the wall by it: a
  // three-body contact in a soft model) and their energy change
  uint64_t n_pushed = 0;
  KSum pw_pushed;
  // the spin channel and the other channels of rough wall and base contacts: pp_rot the pair
  // collisions' change of the rotational energy; pw (pb) is the wall's (base's) total change,
  // pw_par, pw_rot (pb_perp, pb_rot) its parts in z and in the spin (the rest is x, y (z))
  KSum pp_rot, pw_par, pw_rot, pb_perp, pb_rot;
  // a rough wall's vertical impulse on the particles (friction carries part of the weight)
  KSum wall_impulse_z;
};

struct Energies {
  double K_par = 0, K_perp = 0, Phi = 0, K_rot = 0;
};

// The output contract's error estimator (python/granvib/output_contract.toml, [estimator]): the
// delta-method standard error of the ratio q = X / Y of window sums over the B blocks' sums x_k,
// y_k: sqrt(sum_k (x_k - q y_k)^2 / (B (B - 1))) / |Y / B|; NaN when B < 2 or Y = 0.
double block_ratio(const std::vector<double> &x, const std::vector<double> &y);

// the steadiness verdict of the window (the contract's [steadiness]); a measure whose inputs are
// missing is NaN and not counted
struct Steadiness {
  static constexpr double kEnergyDriftMax = 0.02, kBetaGapMax = 3.0, kForceGapMax = 0.02;
  bool steady = true;
  double energy_drift = kNaN, beta_gap = kNaN, force_gap = kNaN;
  std::vector<std::string> reasons;
};

struct Results {
  double time = 0;    // averaging window length
  uint64_t n_pp = 0, n_wall = 0, n_base = 0, n_cell = 0, n_stale = 0;
  uint64_t n_tc_pp = 0, n_tc_wall = 0, n_tc_base = 0, n_slide = 0, n_ride = 0, n_tail = 0;
  uint64_t n_pushed = 0;
  double D_pw_pushed = 0;
  double P_b = 0, D_pp = 0, D_pp_par = 0, D_pp_perp = 0, D_pw = 0;
  double P_b_par = 0, P_b_perp = 0, P_b_rot = 0, D_pw_par = 0, D_pw_perp = 0, D_pw_rot = 0;
  double D_pp_rot = 0, D_pp_rot_err = kNaN, rot_share = 0, rot_share_err = kNaN;
  double delta_K_rot = 0, rot_residual = 0, rot_residual_abs = 0;
  double T_rot = 0, T_rot_err = kNaN;
  // per [[species]] (empty without): N, T (x, y, z, rot) with errors, the rates of its
  // particles' own energy changes in base, wall and pair collisions
  struct Species {
    double N = 0, T[4] = {0, 0, 0, 0}, T_err[4] = {kNaN, kNaN, kNaN, kNaN};
    double P_b = 0, D_pw = 0, D_pp = 0;
  };
  std::vector<Species> species;
  bool rough_boundary = false;    // friction at the wall or base: beta_wall is not beta
  double wall_force_z = 0;        // a rough wall's mean vertical force on the particles
  double P_b_err = kNaN, D_pp_err = kNaN, D_pp_par_err = kNaN, D_pp_perp_err = kNaN,
         D_pw_err = kNaN;
  double delta_Phi = 0, delta_K_par = 0, delta_K_perp = 0;
  double beta = 0, beta_err = 0, beta_wall = 0, beta_wall_err = 0;
  double par_residual = 0, perp_residual = 0;    // relative
  double par_residual_abs = 0, perp_residual_abs = 0;
  double base_force_mean = 0, base_force_err = kNaN, base_force_expected = 0;
  double T[3] = {0, 0, 0}, T_err[3] = {kNaN, kNaN, kNaN};
  uint64_t samples = 0;
  bool wall = true;    // the bed has a wall (beta_wall, and its steadiness gap, are defined)
  Steadiness steady;
};

// the verdict on results whose other members are complete
Steadiness steadiness(const Results &R);

class Tally {
public:
  // a bin's sums, one record per bin and kind of update (a sample writes four sums of a bin, a
  // pair collision two: one line each, where the bins outgrow L2 at large R)
  struct BinSample {
    double n, v2[3];    // particle count and sum of v_a^2 over the samples
  };
  struct BinPP {
    double par, perp;    // D_pp_par, D_pp_perp sums
  };
  // one block's sums of the rates' energy changes, the base impulse and the samples
  struct Block {
    double par = 0, perp = 0, pw = 0, pb = 0, impulse = 0;
    double v2[3] = {0, 0, 0};    // sum of m v_a^2 over the block's samples and all particles
    double samples = 0;          // samples taken in the block
    double pp_rot = 0, rot = 0;    // the pairs' spin change; sum of I |w|^2 over the samples
  };
  // a species' sums in one block: particle samples, m v_a^2, I |w|^2, its energy changes
  struct SpeciesBlock {
    double n = 0, v2[3] = {0, 0, 0}, rot = 0, pb = 0, pw = 0, pp = 0;
  };
  // a species' sums in one z bin of one block (the per-species z profiles): particle samples,
  // their volume in units of a unit sphere's, m v_a^2, I |w|^2
  struct SpeciesBin {
    double n = 0, vol = 0, v2[3] = {0, 0, 0}, rot = 0;
  };
  // a bin's extra sums where spheres spin or differ in size: their volume (units of a unit
  // sphere's) and I |w|^2
  struct BinExtra {
    double vol = 0, rot = 0;
  };

  void setup(const Scene &s, const Window &w);
  // the particles carry spins or sizes (Engine: rough or polydisperse), and the scene has
  // [[species]] (the per-species sums): sample_extra instead of sample, the extra bookings
  bool extra() const { return extra_; }
  int n_species() const { return species_ ? ns_ : 0; }

  // bookings inside the window (the caller decides); `elastic`: the TC model made it elastic
  void pair(double t, const Particle &a, const Particle &b, bool ok, bool elastic,
            const EnergySplit &de)
  {
    ++led.n_pp;
    if (elastic) ++led.n_tc_pp;
    if (!ok) return;
    led.pp_par.add(de.par);
    led.pp_perp.add(de.perp);
    const int k = block_of(t);
    blk_[size_t(k)].par += de.par;
    blk_[size_t(k)].perp += de.perp;
    if (k != cur_block_) enter_block(k);
    if (attribute_particles_) {    // as LAMMPS' per-atom power: half at each centre
      const EnergySplit half{0.5 * de.par, 0.5 * de.perp};
      bin_pp(a.x, a.y, a.z, half);
      bin_pp(b.x, b.y, b.z, half);
    } else {
      bin_pp(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z), de);
    }
  }
  void wall(double t, bool elastic, double de, bool slide, bool tail = false, bool pushed = false)
  {
    ++led.n_wall;
    led.n_tail += tail;
    if (pushed) ++led.n_pushed, led.pw_pushed.add(de);
    led.n_slide += slide;
    if (elastic) ++led.n_tc_wall;
    led.pw.add(de);
    blk_[size_t(block_of(t))].pw += de;
  }
  void base(double t, bool elastic, double de, double impulse, bool ride)
  {
    ++led.n_base;
    led.n_ride += ride;
    if (elastic) ++led.n_tc_base;
    led.pb.add(de);
    led.base_impulse.add(impulse);
    Block &b = blk_[size_t(block_of(t))];
    b.pb += de;
    b.impulse += impulse;
  }
  // the rough or polydisperse parts of a booking: a pair's spin change and each partner's own
  // change (species si, sj); the wall's z and spin parts; the base's x, y and spin parts
  void pair_extra(double t, double rot, int si, double dei, int sj, double dej)
  {
    led.pp_rot.add(rot);
    Block &b = blk_[size_t(block_of(t))];
    b.pp_rot += rot;
    if (species_) {
      sblk(t, si).pp += dei;
      sblk(t, sj).pp += dej;
    }
  }
  void wall_extra(double t, double par, double rot, int s, double de, double impulse_z = 0.0)
  {
    led.wall_impulse_z.add(impulse_z);
    led.pw_par.add(par);
    led.pw_rot.add(rot);
    if (species_) sblk(t, s).pw += de;
  }
  void base_extra(double t, double perp, double rot, int s, double de)
  {
    led.pb_perp.add(perp);
    led.pb_rot.add(rot);
    if (species_) sblk(t, s).pb += de;
  }
  // a riding particle's base work and impulse (no collision)
  void ride(double t, double work, double impulse, int species = 0)
  {
    led.pb.add(work);
    led.base_impulse.add(impulse);
    Block &b = blk_[size_t(block_of(t))];
    b.pb += work;
    b.impulse += impulse;
    if (species_) sblk(t, species).pb += work;
  }
  // one sample of the n particles' states at t (slides: some may be sliding, riding or in a
  // tail, whose windows `tails` holds)
  void sample(const Particle *p, int n, double t, const Fall &g, bool slides, const Tails *tails);
  // the same where the particles have spins, sizes or species (extra()): m v_a^2, I |w|^2, the
  // volumes, the species' sums
  void sample_extra(const Particle *p, const Extra *x, const Kind *kinds, int n, double t,
                    const Fall &g, bool slides, const Tails *tails);

  // Pair collisions' bin updates wait in a batch and are applied a batch at a time, in order
  // (the same sums to the bit): a batch's updates are independent, so their cache misses
  // overlap, where one at each collision stalls it. The engine flushes on every way out of its
  // run loops and before its poll hook, so that readers see complete sums.
  void flush_bins();
  void check_bins_flushed() const;    // throws std::logic_error when updates are pending

  // the results with the window's length T and the energies at its start and at its end (or
  // now) e1, for n particles under gravity g
  // (mass: the particles' total mass, N for unit spheres)
  Results results(double T, bool started, const Energies &e1, size_t n, double g,
                  double mass) const;
  // the blocks the window's first T covers, and the length of each
  int blocks_covered(double T) const;
  std::vector<double> block_lengths(double T) const;

  int nr() const { return nr_; }
  int nzb() const { return nzb_; }
  // bin (ir, iz): z-major, so that a sample's sweep over the particles (in cell order, z
  // slowest) stays in a few z rows of the arrays
  size_t bin_index(int ir, int iz) const { return size_t(iz) * size_t(nr_) + size_t(ir); }
  size_t bins() const { return nbins_; }
  int blocks() const { return int(blk_.size()); }
  // bin b's window sums; its sums in block k; the block's own sums
  const BinSample &bin_sample(size_t b) const { return bin_s_[b]; }
  const BinPP &bin_pp_sums(size_t b) const { return bin_d_[b]; }
  // where extra(): bin b's volume and spin sums, in the window and in block k
  BinExtra bin_extra(size_t b) const { return extra_ ? bin_x_[b] : BinExtra{}; }
  BinExtra bin_extra(int k, size_t b) const;
  // per species (n_species()): its sums in block k, and in z bin iz of block k
  const SpeciesBlock &species_block(int k, int s) const { return sp_blk_[size_t(k * ns_ + s)]; }
  const SpeciesBin &species_bin(int k, int s, int iz) const
  {
    return sp_bin_[(size_t(k) * size_t(ns_) + size_t(s)) * size_t(nzb_) + size_t(iz)];
  }
  double species_count(int s) const { return sp_count_[size_t(s)]; }
  BinSample bin_sample(int k, size_t b) const;
  BinPP bin_pp_sums(int k, size_t b) const;
  const Block &block(int k) const { return blk_[size_t(k)]; }
  uint64_t samples() const { return nsamples_; }

  Ledger led;
  Energies e_start, e_end;

  // the checkpointed sums, each once (Engine::fields), and whether loaded ones fit the window
  // and the bins
  template <class V> void fields(V &v) { visit(*this, v); }
  template <class V> void fields(V &v) const { visit(*this, v); }
  bool fits(const Window &w) const
  {
    const size_t n = nbins_ * blk_.size();
    return blk_.size() == size_t(w.blocks) && bin_s_.size() == nbins_ &&
           bin_d_.size() == nbins_ && snap_s_.size() == n && snap_d_.size() == n &&
           cur_block_ >= 0 && size_t(cur_block_) < blk_.size() &&
           bin_x_.size() == (extra_ ? nbins_ : 0) && snap_x_.size() == (extra_ ? n : 0) &&
           sp_blk_.size() == (species_ ? blk_.size() * size_t(ns_) : 0) &&
           sp_bin_.size() == (species_ ? blk_.size() * size_t(ns_) * size_t(nzb_) : 0);
  }

private:
  template <class Self, class V> static void visit(Self &t, V &v)
  {
    v.pod(t.e_start);
    v.pod(t.e_end);
    v.pod(t.led);
    v.vec(t.blk_);
    v.vec(t.bin_s_);
    v.vec(t.bin_d_);
    v.vec(t.snap_s_);
    v.vec(t.snap_d_);
    v.pod(t.cur_block_);
    v.pod(t.tsum_);
    v.pod(t.nsamples_);
    v.vec(t.bin_x_);
    v.vec(t.snap_x_);
    v.vec(t.sp_blk_);
    v.vec(t.sp_bin_);
    v.pod(t.rsum_);
  }
  SpeciesBlock &sblk(double t, int s) { return sp_blk_[size_t(block_of(t) * ns_ + s)]; }
  int block_of(double t) const
  {
    const int nb = int(blk_.size());
    const int b = int((t - t0_) / len_ * nb);
    return std::clamp(b, 0, nb - 1);
  }
  void bin_pp(double x, double y, double z, const EnergySplit &de)
  {
    const int iz = int(std::floor(z / dz_));
    if (iz < 0 || iz >= nzb_) return;
    const int ir = std::min(nr_ - 1, int(wall_.lateral(x, y) / dr_));
    bin_pend_[bin_pend_n_++] = BinUpdate{bin_index(ir, iz), de.par, de.perp};
    if (bin_pend_n_ == kBinPend) flush_bins();
  }

  Boundary wall_;    // the bins' lateral coordinate
  double t0_ = 0.0, len_ = 1.0, dr_ = 0.5, dz_ = 0.25;
  bool attribute_particles_ = false;    // [bins] attribution = "particles"
  std::vector<Block> blk_;
  int nr_ = 0, nzb_ = 0;
  size_t nbins_ = 0;
  std::vector<BinSample> bin_s_;    // the window's sums
  std::vector<BinPP> bin_d_;
  // block-major: the sums at the start of block k at k * nbins_ (block 0: zero), for the blocks
  // up to the current one
  std::vector<BinSample> snap_s_;
  std::vector<BinPP> snap_d_;
  int cur_block_ = 0;
  void enter_block(int k);    // the bookings reached block k: the copies up to its start
  static constexpr int kBinPend = 32;
  struct BinUpdate {
    size_t b;
    double par, perp;
  };
  BinUpdate bin_pend_[kBinPend];
  int bin_pend_n_ = 0;
  double tsum_[3] = {0, 0, 0};
  uint64_t nsamples_ = 0;
  // rough or polydisperse: the bins' volume and spin sums (running, and block-major copies as
  // snap_s_), the window's I |w|^2 sum; per species: block sums, z bins, counts
  bool extra_ = false, species_ = false, rough_boundary_ = false;
  int ns_ = 1;
  std::vector<BinExtra> bin_x_, snap_x_;
  double rsum_ = 0.0;
  std::vector<SpeciesBlock> sp_blk_;
  std::vector<SpeciesBin> sp_bin_;
  std::vector<double> sp_count_;
};

}    // namespace granvib::edmd

#endif
