// GRANVIB EDMD: summary.json and the profile CSVs (output.h).
#include "output.h"

#include "engine.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace granvib::edmd {

namespace {
std::string num(double v)
{
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string jstr(const std::string &s)
{
  std::string r = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') r += '\\';
    r += c;
  }
  return r + "\"";
}

std::string csvnum(double v)
{
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// the window totals and the errors of one bin's (or slice's) ratios, from its block sums
struct BinStats {
  double n = 0, v2[3] = {0, 0, 0}, par = 0, perp = 0;    // window sums
  double n_err = kNaN, v2_err[3] = {kNaN, kNaN, kNaN}, par_err = kNaN, perp_err = kNaN;
  // the spheres' volume in units of a unit sphere's (n for unit spheres), I |w|^2 / 3
  double vol = 0, rot = 0, vol_err = kNaN, rot_err = kNaN;
};

// the bins b of `bins` summed per block, over the blocks the window covers (len: their lengths)
template <class Bins> BinStats bin_stats(const Tally &t, const Bins &bins,
                                         const std::vector<double> &len)
{
  const int B = int(len.size());
  const size_t nB = len.size();
  std::vector<double> n(nB), v2[3], par(nB), perp(nB), ns(nB), vol(nB), rot(nB);
  for (auto &v : v2) v.assign(nB, 0.0);
  BinStats s;
  const bool x = t.extra();
  for (const size_t b : bins) {    // the window's sums (in bin order, as the profiles add them)
    const Tally::BinSample &q = t.bin_sample(b);
    const Tally::BinPP &d = t.bin_pp_sums(b);
    if (x) {
      const Tally::BinExtra e = t.bin_extra(b);
      s.vol += e.vol;
      s.rot += e.rot / 3.0;
    }
    s.n += q.n;
    for (int a = 0; a < 3; ++a) s.v2[a] += q.v2[a];
    s.par += d.par;
    s.perp += d.perp;
  }
  for (int k = 0; k < B; ++k) {
    ns[size_t(k)] = t.block(k).samples;
    for (const size_t b : bins) {
      const Tally::BinSample q = t.bin_sample(k, b);
      const Tally::BinPP d = t.bin_pp_sums(k, b);
      n[size_t(k)] += q.n;
      if (x) {
        const Tally::BinExtra e = t.bin_extra(k, b);
        vol[size_t(k)] += e.vol;
        rot[size_t(k)] += e.rot / 3.0;
      }
      for (int a = 0; a < 3; ++a) v2[a][size_t(k)] += q.v2[a];
      par[size_t(k)] += d.par;
      perp[size_t(k)] += d.perp;
    }
  }
  s.n_err = block_ratio(n, ns);
  for (int a = 0; a < 3; ++a) s.v2_err[a] = block_ratio(v2[a], n);
  if (x) {
    s.vol_err = block_ratio(vol, ns);
    s.rot_err = block_ratio(rot, n);
  } else {    // unit spheres, no spin
    s.vol = s.n;
    s.vol_err = s.n_err;
    s.rot_err = s.n > 0 ? 0.0 : kNaN;
  }
  s.par_err = block_ratio(par, len);
  s.perp_err = block_ratio(perp, len);
  return s;
}

}    // namespace

std::string summary_json(const Engine &e, double wall_seconds, uint64_t events, uint64_t collisions)
{
  const Results R = e.results();
  const Scene &scene = e.scene();
  const Window &win = e.window();
  const Engine::SchedStats stats = e.sched_stats();
  const uint64_t coll = R.n_pp + R.n_wall + R.n_base;
  const Steadiness &st = R.steady;
  std::ostringstream o;
  // the keys of the output contract (python/granvib/output_contract.toml), in its order; the
  // hard engine's own under "hard"
  o << "{\n  \"engine\": \"hard\",\n  \"contract\": " << kContractVersion
    << ",\n  \"scene\": " << scene.to_json() << ",\n  \"time\": " << num(R.time)
    << ",\n  \"t_start\": " << num(win.start) << ",\n  \"t_end\": " << num(win.end)
    << ",\n  \"window\": {\"start\": " << num(win.start) << ", \"end\": " << num(win.end)
    << ", \"block\": " << num(win.block) << ", \"blocks\": " << win.blocks
    << ", \"periods_per_block\": " << win.periods_per_block
    << ", \"period\": " << num(1.0 / scene.frequency) << "}"
    << ",\n  \"finished\": " << (e.finished() ? "true" : "false")
    << ",\n  \"samples\": " << R.samples << ",\n  \"P_b\": " << num(R.P_b)
    << ",\n  \"P_b_err\": " << num(R.P_b_err) << ",\n  \"D_pp\": " << num(R.D_pp)
    << ",\n  \"D_pp_err\": " << num(R.D_pp_err) << ",\n  \"D_pp_par\": " << num(R.D_pp_par)
    << ",\n  \"D_pp_par_err\": " << num(R.D_pp_par_err)
    << ",\n  \"D_pp_perp\": " << num(R.D_pp_perp)
    << ",\n  \"D_pp_perp_err\": " << num(R.D_pp_perp_err) << ",\n  \"D_pw\": " << num(R.D_pw)
    << ",\n  \"D_pw_err\": " << num(R.D_pw_err) << ",\n  \"delta_Phi\": " << num(R.delta_Phi)
    << ",\n  \"delta_K_par\": " << num(R.delta_K_par)
    << ",\n  \"delta_K_perp\": " << num(R.delta_K_perp) << ",\n  \"delta_K_rot\": "
    << num(R.delta_K_rot) << ",\n  \"P_b_par\": " << num(R.P_b_par) << ",\n  \"P_b_perp\": "
    << num(R.P_b_perp) << ",\n  \"P_b_rot\": " << num(R.P_b_rot) << ",\n  \"D_pw_par\": "
    << num(R.D_pw_par) << ",\n  \"D_pw_perp\": " << num(R.D_pw_perp)
    << ",\n  \"D_pw_rot\": " << num(R.D_pw_rot) << ",\n  \"D_pp_rot\": " << num(R.D_pp_rot)
    << ",\n  \"D_pp_rot_err\": " << num(R.D_pp_rot_err) << ",\n  \"rot_share\": "
    << num(R.rot_share) << ",\n  \"rot_share_err\": " << num(R.rot_share_err)
    << ",\n  \"beta\": " << num(R.beta)
    << ",\n  \"beta_err\": " << num(R.beta_err) << ",\n  \"beta_wall\": " << num(R.beta_wall)
    << ",\n  \"beta_wall_err\": " << num(R.beta_wall_err)
    << ",\n  \"balance\": {\"par_residual\": " << num(R.par_residual)
    << ", \"perp_residual\": " << num(R.perp_residual)
    << ", \"rot_residual\": " << num(R.rot_residual)
    << ", \"par_residual_abs\": " << num(R.par_residual_abs)
    << ", \"perp_residual_abs\": " << num(R.perp_residual_abs)
    << ", \"rot_residual_abs\": " << num(R.rot_residual_abs) << "},\n  \"base_force_mean\": "
    << num(R.base_force_mean) << ",\n  \"base_force_err\": " << num(R.base_force_err)
    << ",\n  \"base_force_expected\": " << num(R.base_force_expected)
    << ",\n  \"T\": {\"x\": " << num(R.T[0]) << ", \"y\": " << num(R.T[1])
    << ", \"z\": " << num(R.T[2]) << ", \"rot\": " << num(R.T_rot)
    << "},\n  \"T_err\": {\"x\": " << num(R.T_err[0]) << ", \"y\": " << num(R.T_err[1])
    << ", \"z\": " << num(R.T_err[2]) << ", \"rot\": " << num(R.T_rot_err) << "},\n  \"species\": {";
  for (size_t k = 0; k < R.species.size(); ++k) {
    const Results::Species &q = R.species[k];
    const auto share = [](double x, double total) { return total != 0.0 ? x / total : kNaN; };
    o << (k ? ", " : "") << jstr(scene.species[k].name) << ": {\"N\": " << num(q.N)
      << ", \"diameter\": " << num(scene.species[k].diameter)
      << ", \"mass\": " << num(scene.species[k].mass) << ", \"T\": {\"x\": " << num(q.T[0])
      << ", \"y\": " << num(q.T[1]) << ", \"z\": " << num(q.T[2]) << ", \"rot\": "
      << num(q.T[3]) << "}, \"T_err\": {\"x\": " << num(q.T_err[0]) << ", \"y\": "
      << num(q.T_err[1]) << ", \"z\": " << num(q.T_err[2]) << ", \"rot\": " << num(q.T_err[3])
      << "}, \"P_b\": " << num(q.P_b) << ", \"D_pw\": " << num(q.D_pw) << ", \"D_pp\": "
      << num(q.D_pp) << ", \"share\": {\"P_b\": " << num(share(q.P_b, R.P_b))
      << ", \"D_pw\": " << num(share(q.D_pw, R.D_pw)) << ", \"D_pp\": "
      << num(share(q.D_pp, R.D_pp)) << "}}";
  }
  o << "},\n  \"steady\": {\"verdict\": \"" << (st.steady ? "steady" : "unsteady")
    << "\", \"energy_drift\": " << num(st.energy_drift) << ", \"beta_gap\": " << num(st.beta_gap)
    << ", \"force_gap\": " << num(st.force_gap) << ", \"reasons\": [";
  for (size_t k = 0; k < st.reasons.size(); ++k) o << (k ? ", " : "") << jstr(st.reasons[k]);
  o << "]},\n  \"counts\": {\"pp\": " << R.n_pp << ", \"wall\": " << R.n_wall
    << ", \"base\": " << R.n_base << ", \"cell\": " << R.n_cell << ", \"stale\": " << R.n_stale
    << ", \"total\": " << (coll + R.n_cell) << ", \"tc_elastic_pp\": " << R.n_tc_pp
    << ", \"tc_elastic_wall\": " << R.n_tc_wall << ", \"tc_elastic_base\": " << R.n_tc_base
    << ", \"wall_pushed\": " << R.n_pushed << ", \"wall_in_tails\": " << R.n_tail
    << ", \"wall_events\": " << (R.n_wall - R.n_tail) << ", \"slide_starts\": " << R.n_slide
    << ", \"sliding_at_end\": " << e.sliding_now() << ", \"ride_starts\": " << R.n_ride
    << ", \"riding_at_end\": " << e.riding_now()
    << "},\n  \"performance\": {\"wall_seconds\": " << num(wall_seconds)
    << ", \"events\": " << events << ", \"events_per_second\": "
    << num(wall_seconds > 0 ? double(events) / wall_seconds : 0.0)
    << ", \"collisions_per_second\": "
    << num(wall_seconds > 0 ? double(collisions) / wall_seconds : 0.0)
    << ", \"collisions\": " << collisions << ", \"scheduler\": {\"full_scans\": "
    << stats.full_scans << ", \"stale_memo\": " << stats.stale_memo
    << ", \"stale_rescan\": " << stats.stale_rescan << ", \"cross_memo\": " << stats.cross_memo
    << ", \"cross_rescan\": " << stats.cross_rescan << "}}"
    // the wall hits at the instant of a pair collision (counts.wall_pushed) and their energy
    // change rate
    << ",\n  \"hard\": {\"D_pw_pushed\": " << num(R.D_pw_pushed)
    << ", \"wall_force_z\": " << num(R.wall_force_z) << "}\n}\n";
  return o.str();
}

std::string profiles_map_csv(const Engine &e)
{
  const Tally &t = e.tally();
  t.check_bins_flushed();
  const Results R = e.results();
  const Scene &scene = e.scene();
  const Boundary &wall = e.boundary();
  const int nr = t.nr(), nzb = t.nzb();
  const uint64_t nsamples = t.samples();
  const std::vector<double> len = t.block_lengths(R.time);
  const std::string l = wall.lateral_name();
  std::ostringstream o;
  // (the *_err columns: standard errors over the window's blocks, the output contract's
  // block_ratio; nan with fewer than 2 blocks)
  o << l
    << ",z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp,eta_err,T_x_err,T_y_err,T_z_err,D_pp_par_err,"
       "D_pp_perp_err,T_rot,T_rot_err\n";
  if (wall.periodic())
    o << "# GRANVIB EDMD profiles on (x; z) slab bins of the periodic box (each box_y deep): x = "
         "bin centre from the box's low edge, z = bin centre (d); z from the mean base height\n";
  else
    o << "# GRANVIB EDMD profiles on annular (r; z) bins: r and z = bin centres (d); z from the "
         "mean base height\n";
  o << "# eta = packing fraction: the mean volume of the spheres in the bin / V; T_a = m <v_a^2>, "
       "T_rot = <I |w|^2> / 3 (m g d); nan if the bin was never occupied\n"
       "# D_pp_par and D_pp_perp = sum of pair-collision energy changes binned (attribution = "
    << scene.attribution
    << ": contact = at the contact point, particles = half at each centre) / (t V)  (m g d / "
       "(d^3 sqrt(d/g)))\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples << "; d" << l << " = " << scene.dr
    << "; dz = " << scene.dz;
  if (wall.periodic())
    o << "; box = " << scene.box_x << " x " << scene.box_y << "\n";
  else
    o << "; R = " << scene.radius << "\n";
  const double L = wall.extent();
  const double nan = std::nan("");
  for (int ir = 0; ir < nr; ++ir) {
    const double r0 = ir * scene.dr, r1 = std::min(L, (ir + 1) * scene.dr);
    const double rc = 0.5 * (r0 + r1);
    for (int iz = 0; iz < nzb; ++iz) {
      const size_t bins[1] = {t.bin_index(ir, iz)};
      const BinStats s = bin_stats(t, bins, len);
      const double V = wall.bin_area(r0, r1) * scene.dz;
      const double n = s.n;
      const double eta = nsamples ? s.vol / double(nsamples) * (kPi / 6.0) / V : 0.0;
      o << csvnum(rc) << ',' << csvnum((iz + 0.5) * scene.dz) << ',' << csvnum(eta) << ','
        << csvnum(n > 0 ? s.v2[0] / n : nan) << ',' << csvnum(n > 0 ? s.v2[1] / n : nan) << ','
        << csvnum(n > 0 ? s.v2[2] / n : nan) << ','
        << csvnum(R.time > 0 ? s.par / (R.time * V) : 0.0) << ','
        << csvnum(R.time > 0 ? s.perp / (R.time * V) : 0.0) << ','
        << csvnum(s.vol_err * (kPi / 6.0) / V) << ',' << csvnum(s.v2_err[0]) << ','
        << csvnum(s.v2_err[1]) << ',' << csvnum(s.v2_err[2]) << ',' << csvnum(s.par_err / V)
        << ',' << csvnum(s.perp_err / V) << ',' << csvnum(n > 0 ? s.rot / n : nan) << ','
        << csvnum(s.rot_err) << '\n';
    }
  }
  return o.str();
}

std::string profiles_z_csv(const Engine &e)
{
  const Tally &t = e.tally();
  t.check_bins_flushed();
  const Results R = e.results();
  const Scene &scene = e.scene();
  const int nr = t.nr(), nzb = t.nzb();
  const uint64_t nsamples = t.samples();
  const std::vector<double> len = t.block_lengths(R.time);
  std::ostringstream o;
  o << "z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp,eta_err,T_x_err,T_y_err,T_z_err,D_pp_par_err,"
       "D_pp_perp_err,T_rot,T_rot_err\n";
  o << "# GRANVIB EDMD profiles on z slices (bin centres in d; z from the mean base height)\n"
       "# eta = the spheres' mean volume in the slice / (A dz), A the cross-section (pi R^2, or "
       "box_x box_y); T_a = m <v_a^2>, T_rot = <I |w|^2> / 3 over the slice (m g d)\n"
       "# D_pp_par(z) and D_pp_perp(z) = the cross-section's integral of D = slice sum / (t dz) "
       "(m g d / (d sqrt(d/g))); Sum D(z) dz = D_pp\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples << "; dz = " << scene.dz << "\n";
  std::vector<size_t> bins(static_cast<size_t>(nr));
  const double V = e.boundary().area() * scene.dz;
  const double nan = std::nan("");
  for (int iz = 0; iz < nzb; ++iz) {
    for (int ir = 0; ir < nr; ++ir) bins[size_t(ir)] = t.bin_index(ir, iz);
    const BinStats s = bin_stats(t, bins, len);
    const double n = s.n;
    o << csvnum((iz + 0.5) * scene.dz) << ','
      << csvnum(nsamples ? s.vol / double(nsamples) * (kPi / 6.0) / V : 0.0) << ','
      << csvnum(n > 0 ? s.v2[0] / n : nan) << ',' << csvnum(n > 0 ? s.v2[1] / n : nan) << ','
      << csvnum(n > 0 ? s.v2[2] / n : nan) << ','
      << csvnum(R.time > 0 ? s.par / (R.time * scene.dz) : 0.0) << ','
      << csvnum(R.time > 0 ? s.perp / (R.time * scene.dz) : 0.0) << ','
      << csvnum(s.vol_err * (kPi / 6.0) / V) << ',' << csvnum(s.v2_err[0]) << ','
      << csvnum(s.v2_err[1]) << ',' << csvnum(s.v2_err[2]) << ','
      << csvnum(s.par_err / scene.dz) << ',' << csvnum(s.perp_err / scene.dz) << ','
      << csvnum(n > 0 ? s.rot / n : nan) << ',' << csvnum(s.rot_err) << '\n';
  }
  return o.str();
}

std::string species_z_csv(const Engine &e, int sp)
{
  const Tally &t = e.tally();
  const Results R = e.results();
  const Scene &scene = e.scene();
  const int nzb = t.nzb();
  const uint64_t nsamples = t.samples();
  const int B = int(t.block_lengths(R.time).size());
  std::ostringstream o;
  o << "z,eta,T_x,T_y,T_z,T_rot,eta_err,T_x_err,T_y_err,T_z_err,T_rot_err\n";
  o << "# GRANVIB EDMD z profile of the species " << scene.species[size_t(sp)].name
    << " (diameter " << scene.species[size_t(sp)].diameter << ", mass "
    << scene.species[size_t(sp)].mass
    << "): eta = its spheres' mean volume in the slice / (A dz); T_a = m <v_a^2>, T_rot = <I "
       "|w|^2> / 3 over its particles in the slice (m g d)\n# t = "
    << num(R.time) << "; samples = " << nsamples << "; dz = " << scene.dz << "\n";
  const double V = e.boundary().area() * scene.dz;
  const double nan = std::nan("");
  const size_t nB = static_cast<size_t>(B);
  std::vector<double> n(nB), vol(nB), ns(nB), q[4];
  for (int iz = 0; iz < nzb; ++iz) {
    for (auto &v : q) v.assign(nB, 0.0);
    double N = 0, Vol = 0, Q[4] = {0, 0, 0, 0};
    for (int k = 0; k < B; ++k) {
      const Tally::SpeciesBin &b = t.species_bin(k, sp, iz);
      n[size_t(k)] = b.n, vol[size_t(k)] = b.vol, ns[size_t(k)] = t.block(k).samples;
      for (int a = 0; a < 3; ++a) q[a][size_t(k)] = b.v2[a];
      q[3][size_t(k)] = b.rot / 3.0;
      N += b.n, Vol += b.vol;
      for (int a = 0; a < 4; ++a) Q[a] += q[a][size_t(k)];
    }
    o << csvnum((iz + 0.5) * scene.dz) << ','
      << csvnum(nsamples ? Vol / double(nsamples) * (kPi / 6.0) / V : 0.0);
    for (int a = 0; a < 4; ++a) o << ',' << csvnum(N > 0 ? Q[a] / N : nan);
    o << ',' << csvnum(block_ratio(vol, ns) * (kPi / 6.0) / V);
    for (int a = 0; a < 4; ++a) o << ',' << csvnum(block_ratio(q[a], n));
    o << '\n';
  }
  return o.str();
}

}    // namespace granvib::edmd
