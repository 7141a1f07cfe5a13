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

std::string csvnum(double v)
{
  if (!std::isfinite(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

}    // namespace

std::string summary_json(const Engine &e, double wall_seconds, uint64_t events, uint64_t collisions)
{
  const Results R = e.results();
  const Scene &scene = e.scene();
  const Window &win = e.window();
  const Engine::SchedStats stats = e.sched_stats();
  const uint64_t coll = R.n_pp + R.n_wall + R.n_base;
  std::ostringstream o;
  o << "{\n  \"engine\": \"hard\",\n  \"version\": 1,\n  \"scene\": " << scene.to_json()
    << ",\n  \"time\": " << num(R.time) << ",\n  \"t_start\": " << num(win.start)
    << ",\n  \"t_end\": " << num(win.end) << ",\n  \"window\": {\"start\": " << num(win.start) << ", \"end\": " << num(win.end) << ", \"block\": " << num(win.block) << ", \"blocks\": " << win.blocks << ", \"periods_per_block\": " << win.periods_per_block << ", \"period\": " << num(1.0 / scene.frequency) << "}" << ",\n  \"finished\": " << (e.finished() ? "true" : "false")
    << ",\n  \"counts\": {\"pp\": " << R.n_pp << ", \"wall\": " << R.n_wall
    << ", \"base\": " << R.n_base << ", \"cell\": " << R.n_cell << ", \"stale\": " << R.n_stale
    << ", \"total\": " << (coll + R.n_cell) << ", \"tc_elastic_pp\": " << R.n_tc_pp
    << ", \"tc_elastic_wall\": " << R.n_tc_wall << ", \"tc_elastic_base\": " << R.n_tc_base
    << ", \"wall_pushed\": " << R.n_pushed << ", \"wall_in_tails\": " << R.n_tail << ", \"wall_events\": " << (R.n_wall - R.n_tail)
    << ", \"slide_starts\": " << R.n_slide << ", \"sliding_at_end\": " << e.sliding_now()
    << ", \"ride_starts\": " << R.n_ride << ", \"riding_at_end\": " << e.riding_now()
    << "},\n  \"P_b\": " << num(R.P_b)
    << ",\n  \"D_pp\": " << num(R.D_pp) << ",\n  \"D_pp_par\": " << num(R.D_pp_par)
    << ",\n  \"D_pp_perp\": " << num(R.D_pp_perp) << ",\n  \"D_pw\": " << num(R.D_pw)
    << ",\n  \"D_pw_pushed\": " << num(R.D_pw_pushed)
    << ",\n  \"delta_Phi\": " << num(R.delta_Phi) << ",\n  \"delta_K_par\": " << num(R.delta_K_par)
    << ",\n  \"delta_K_perp\": " << num(R.delta_K_perp) << ",\n  \"beta\": " << num(R.beta)
    << ",\n  \"beta_err\": " << num(R.beta_err) << ",\n  \"beta_wall\": " << num(R.beta_wall)
    << ",\n  \"beta_wall_err\": " << num(R.beta_wall_err)
    << ",\n  \"balance\": {\"par_residual\": " << num(R.par_residual)
    << ", \"perp_residual\": " << num(R.perp_residual)
    << ", \"par_residual_abs\": " << num(R.par_residual_abs)
    << ", \"perp_residual_abs\": " << num(R.perp_residual_abs) << "},\n  \"base_force_mean\": "
    << num(R.base_force_mean) << ",\n  \"base_force_expected\": "
    << num(double(e.particles().size()) * scene.gravity) << ",\n  \"T\": {\"x\": " << num(R.T[0])
    << ", \"y\": " << num(R.T[1]) << ", \"z\": " << num(R.T[2])
    << "},\n  \"samples\": " << R.samples << ",\n  \"performance\": {\"wall_seconds\": "
    << num(wall_seconds) << ", \"events\": " << events << ", \"events_per_second\": "
    << num(wall_seconds > 0 ? double(events) / wall_seconds : 0.0)
    << ", \"collisions_per_second\": "
    << num(wall_seconds > 0 ? double(collisions) / wall_seconds : 0.0)
    << ", \"collisions\": " << collisions << ", \"scheduler\": {\"full_scans\": "
    << stats.full_scans << ", \"stale_memo\": " << stats.stale_memo
    << ", \"stale_rescan\": " << stats.stale_rescan << ", \"cross_memo\": " << stats.cross_memo
    << ", \"cross_rescan\": " << stats.cross_rescan << "}}\n}\n";
  return o.str();
}

std::string profiles_rz_csv(const Engine &e)
{
  const Tally &t = e.tally();
  t.check_bins_flushed();
  const Results R = e.results();
  const Scene &scene = e.scene();
  const int nr = t.nr(), nzb = t.nzb();
  const uint64_t nsamples = t.samples();
  std::ostringstream o;
  o << "r,z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp\n";
  o << "# GRANVIB EDMD profiles on annular (r; z) bins: r and z = bin centres (d); z from the mean "
       "base height\n"
       "# eta = packing fraction <n> pi d^3 / (6 V); T_a = m <v_a^2> (m g d); nan if the bin was "
       "never occupied\n"
       "# D_pp_par and D_pp_perp = sum of pair-collision energy changes binned (attribution = "
    << scene.attribution
    << ": contact = at the contact point, particles = half at each centre) / (t V)  (m g d / "
       "(d^3 sqrt(d/g)))\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples << "; dr = " << scene.dr
    << "; dz = " << scene.dz << "; R = " << scene.radius << "\n";
  const double R2 = scene.radius;
  for (int ir = 0; ir < nr; ++ir) {
    const double r0 = ir * scene.dr, r1 = std::min(R2, (ir + 1) * scene.dr);
    const double rc = 0.5 * (r0 + r1);
    for (int iz = 0; iz < nzb; ++iz) {
      const size_t b = t.bin_index(ir, iz);
      const double V = kPi * (r1 * r1 - r0 * r0) * scene.dz;
      const Tally::BinSample &s = t.bin_sample(b);
      const double n = s.n;
      const double eta = nsamples ? n / double(nsamples) * (kPi / 6.0) / V : 0.0;
      const double nan = std::nan("");
      o << csvnum(rc) << ',' << csvnum((iz + 0.5) * scene.dz) << ',' << csvnum(eta) << ','
        << csvnum(n > 0 ? s.v2[0] / n : nan) << ',' << csvnum(n > 0 ? s.v2[1] / n : nan) << ','
        << csvnum(n > 0 ? s.v2[2] / n : nan) << ','
        << csvnum(R.time > 0 ? t.bin_pp_sums(b).par / (R.time * V) : 0.0) << ','
        << csvnum(R.time > 0 ? t.bin_pp_sums(b).perp / (R.time * V) : 0.0) << '\n';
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
  std::ostringstream o;
  o << "z,eta,T_x,T_y,T_z,D_pp_par,D_pp_perp\n";
  o << "# GRANVIB EDMD profiles on z slices (bin centres in d; z from the mean base height)\n"
       "# eta = <n> pi d^3 / (6 pi R^2 dz); T_a = m <v_a^2> over the slice (m g d)\n"
       "# D_pp_par(z) and D_pp_perp(z) = 2 pi Int D(r,z) r dr = slice sum / (t dz) (m g d / (d "
       "sqrt(d/g))); Sum D(z) dz = D_pp\n"
       "# t = "
    << num(R.time) << "; samples = " << nsamples << "; dz = " << scene.dz << "\n";
  for (int iz = 0; iz < nzb; ++iz) {
    double n = 0, v2[3] = {0, 0, 0}, dp = 0, dq = 0;
    for (int ir = 0; ir < nr; ++ir) {
      const size_t b = t.bin_index(ir, iz);
      n += t.bin_sample(b).n;
      for (int a = 0; a < 3; ++a) v2[a] += t.bin_sample(b).v2[a];
      dp += t.bin_pp_sums(b).par;
      dq += t.bin_pp_sums(b).perp;
    }
    const double V = kPi * scene.radius * scene.radius * scene.dz;
    const double nan = std::nan("");
    o << csvnum((iz + 0.5) * scene.dz) << ','
      << csvnum(nsamples ? n / double(nsamples) * (kPi / 6.0) / V : 0.0) << ','
      << csvnum(n > 0 ? v2[0] / n : nan) << ',' << csvnum(n > 0 ? v2[1] / n : nan) << ','
      << csvnum(n > 0 ? v2[2] / n : nan) << ','
      << csvnum(R.time > 0 ? dp / (R.time * scene.dz) : 0.0) << ','
      << csvnum(R.time > 0 ? dq / (R.time * scene.dz) : 0.0) << '\n';
  }
  return o.str();
}

}    // namespace granvib::edmd
