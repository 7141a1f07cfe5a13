// GRANVIB EDMD: the curved particles' singles and cells, and the neighbour scan's screen (predict.h).
#include "predict.h"

#include "tail.h"

#include <stdexcept>
#include <string>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace granvib::edmd {

void fill_singles_curved(SingleCache &sc, const Particle &a, double rw, const Base &base,
                         double g)
{
  sc.tw = sliding(a) ? kInf : predict_wall(a, rw);
  const double h0 = a.z - 0.5 - base.amplitude;
  double vb;
  sc.ts = riding(a) ? base.ride_end(a, g, &vb) : h0 > 0.0 ? a.t + first_descent(h0, a.vz, g) : a.t;
  sc.tb = kInf;
}

double predict_cell_curved(const Particle &q, double now, const CellGrid &grid, const Fall &f,
                           int *face)
{
  if (!follow_rider(q, f)) return predict_cell_t<true>(q, now, grid, f.g, face);
  int fz;
  const double txy = predict_cell_t<true, false>(q, now, grid, f.g, face);
  const double tz = ride_cell_crossing(q, now, grid, f, &fz);
  if (tz < txy) *face = fz;
  return tz < txy ? tz : txy;
}

// merge a pair event at t < r.h with partner k into the memo: the two earliest are kept (first
// strict minimum first), an entry pushed out or not stored lowers the horizon to its time
inline void memo_merge(PairMemo &r, double t, int k, uint32_t count)
{
  if (t < r.t2) {
    if (r.k2 >= 0) r.h = r.t2;    // pushed out (t2 < h)
    if (t < r.t1) {
      r.t2 = r.t1, r.k2 = r.k1, r.c2 = r.c1;
      r.t1 = t, r.k1 = k, r.c1 = count;
    } else {
      r.t2 = t, r.k2 = k, r.c2 = count;
    }
  } else {
    r.h = t;    // t2 <= t < h: not stored
  }
}

void PairScan::resize(size_t n)
{
  // + 1: CellGrid::gather writes one entry ahead; + 3: the vector screen pads the list to a
  // multiple of 4
  const size_t cap = n + 4;
  idx_.resize(cap);
  sel_.resize(cap);
  for (auto &v : s_) v.resize(cap);
}

namespace {
#if defined(__x86_64__) && !defined(__FMA__)
#define GRANVIB_SIMD_SCAN 1
bool cpu_has_avx2()
{
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
// lane permutations that pack the lanes set in a 4-bit mask to the front: for 4 doubles (as
// pairs of 32-bit lanes) and for 4 int32
struct PackTables {
  alignas(32) int32_t d[16][8];
  alignas(32) int32_t i[16][8];
  PackTables()
  {
    for (int m = 0; m < 16; ++m) {
      int n = 0;
      for (int j = 0; j < 4; ++j)
        if (m >> j & 1) {
          d[m][2 * n] = 2 * j, d[m][2 * n + 1] = 2 * j + 1, i[m][n] = j;
          ++n;
        }
      for (; n < 4; ++n) d[m][2 * n] = 0, d[m][2 * n + 1] = 1, i[m][n] = 0;
      for (int j = 4; j < 8; ++j) i[m][j] = 0;
    }
  }
};
const PackTables kPack;
const int32_t (&kPackD)[16][8] = kPack.d;
const int32_t (&kPackI)[16][8] = kPack.i;

// The screen of PairScan::scan_t four candidates at a time (AVX2, no FMA: every operation is the
// scalar one, in the same order, so the values and the survivors are bit for bit the same; a
// build with FMA (GRANVIB_NATIVE) contracts the scalar code and keeps it). The candidates' hot
// lines are loaded as two 4-double halves and transposed; the survivors (~1 per scan) are packed
// and stored without a branch (a branch on the mask lost: headline 0.983). The caller pads the
// list to a multiple of 4 with the particle itself (never a survivor). Returns the survivor
// count.
// kPoly: each pair's contact distance r_a + r_b from the radii (Extra::r; with images, a copy's
// index is its `next`), the same operations as the scalar screen
template <bool kFresh, bool kPoly = false>
__attribute__((target("avx2"))) int
screen_avx2(const Particle *__restrict pp, const Particle &a, const int32_t *__restrict idx, int n,
            double g, double bound, double *__restrict str, double *__restrict sbb,
            double *__restrict scc, double *__restrict sds, int32_t *__restrict sel,
            const Extra *radii = nullptr, bool images = false, double ra = 0.0)
{
  const __m256d ax = _mm256_set1_pd(a.x), ay = _mm256_set1_pd(a.y), az = _mm256_set1_pd(a.z);
  const __m256d avx = _mm256_set1_pd(a.vx), avy = _mm256_set1_pd(a.vy);
  const __m256d avz = _mm256_set1_pd(a.vz), at = _mm256_set1_pd(a.t);
  const __m256d hg = _mm256_set1_pd(0.5 * g), gv = _mm256_set1_pd(g);
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d vbound = _mm256_set1_pd(bound), k2 = _mm256_set1_pd(2.000001);
  const __m256d sign = _mm256_set1_pd(-0.0);
  int ns = 0;
  for (int q = 0; q < n; q += 4) {
    const double *pa = &pp[idx[q]].x, *pb = &pp[idx[q + 1]].x;
    const double *pc = &pp[idx[q + 2]].x, *pd = &pp[idx[q + 3]].x;
    const __m256d la = _mm256_load_pd(pa), lb = _mm256_load_pd(pb);
    const __m256d lc = _mm256_load_pd(pc), ld = _mm256_load_pd(pd);
    const __m256d ha = _mm256_load_pd(pa + 4), hb = _mm256_load_pd(pb + 4);
    const __m256d hc = _mm256_load_pd(pc + 4), hd = _mm256_load_pd(pd + 4);
    // lo: x y z vx, hi: vy vz t (count, next)
    const __m256d l0 = _mm256_unpacklo_pd(la, lb), l1 = _mm256_unpackhi_pd(la, lb);
    const __m256d l2 = _mm256_unpacklo_pd(lc, ld), l3 = _mm256_unpackhi_pd(lc, ld);
    const __m256d h0 = _mm256_unpacklo_pd(ha, hb), h1 = _mm256_unpackhi_pd(ha, hb);
    const __m256d h2 = _mm256_unpacklo_pd(hc, hd), h3 = _mm256_unpackhi_pd(hc, hd);
    const __m256d bx = _mm256_permute2f128_pd(l0, l2, 0x20);
    const __m256d bz = _mm256_permute2f128_pd(l0, l2, 0x31);
    const __m256d by = _mm256_permute2f128_pd(l1, l3, 0x20);
    const __m256d bvx = _mm256_permute2f128_pd(l1, l3, 0x31);
    const __m256d bvy = _mm256_permute2f128_pd(h0, h2, 0x20);
    const __m256d tb = _mm256_permute2f128_pd(h0, h2, 0x31);
    const __m256d bvz = _mm256_permute2f128_pd(h1, h3, 0x20);
    __m256d tr, dx, dy, dz, dvz;
    if constexpr (kFresh) {
      tr = at;
      const __m256d db = _mm256_sub_pd(at, tb);
      dx = _mm256_sub_pd(_mm256_add_pd(bx, _mm256_mul_pd(bvx, db)), ax);
      dy = _mm256_sub_pd(_mm256_add_pd(by, _mm256_mul_pd(bvy, db)), ay);
      dz = _mm256_sub_pd(_mm256_sub_pd(_mm256_add_pd(bz, _mm256_mul_pd(bvz, db)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, db), db)),
                         az);
      dvz = _mm256_sub_pd(_mm256_sub_pd(bvz, _mm256_mul_pd(gv, db)), avz);
    } else {
      tr = _mm256_blendv_pd(tb, at, _mm256_cmp_pd(at, tb, _CMP_GE_OQ));    // at >= tb ? at : tb
      const __m256d da = _mm256_sub_pd(tr, at), db = _mm256_sub_pd(tr, tb);
      dx = _mm256_sub_pd(_mm256_add_pd(bx, _mm256_mul_pd(bvx, db)),
                         _mm256_add_pd(ax, _mm256_mul_pd(avx, da)));
      dy = _mm256_sub_pd(_mm256_add_pd(by, _mm256_mul_pd(bvy, db)),
                         _mm256_add_pd(ay, _mm256_mul_pd(avy, da)));
      dz = _mm256_sub_pd(_mm256_sub_pd(_mm256_add_pd(bz, _mm256_mul_pd(bvz, db)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, db), db)),
                         _mm256_sub_pd(_mm256_add_pd(az, _mm256_mul_pd(avz, da)),
                                       _mm256_mul_pd(_mm256_mul_pd(hg, da), da)));
      dvz = _mm256_sub_pd(_mm256_sub_pd(bvz, _mm256_mul_pd(gv, db)),
                          _mm256_sub_pd(avz, _mm256_mul_pd(gv, da)));
    }
    const __m256d dvx = _mm256_sub_pd(bvx, avx), dvy = _mm256_sub_pd(bvy, avy);
    const __m256d bb = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dvx), _mm256_mul_pd(dy, dvy)),
                                     _mm256_mul_pd(dz, dvz));
    __m256d sig2 = one;
    if constexpr (kPoly) {
      const auto rad = [&](int k) { return radii[images ? pp[k].next : k].r; };
      const __m256d rb = _mm256_set_pd(rad(idx[q + 3]), rad(idx[q + 2]), rad(idx[q + 1]), rad(idx[q]));
      const __m256d s = _mm256_add_pd(_mm256_set1_pd(ra), rb);
      sig2 = _mm256_mul_pd(s, s);
    }
    const __m256d cc =
        _mm256_sub_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                    _mm256_mul_pd(dz, dz)),
                      sig2);
    const __m256d v2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(dvx, dvx), _mm256_mul_pd(dvy, dvy)), _mm256_mul_pd(dvz, dvz));
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bb, bb), _mm256_mul_pd(v2, cc));
    const __m256d lim =
        _mm256_mul_pd(_mm256_mul_pd(k2, _mm256_sub_pd(vbound, tr)), _mm256_xor_pd(bb, sign));
    const __m256d hit =
        _mm256_and_pd(_mm256_cmp_pd(bb, zero, _CMP_LT_OQ),
                      _mm256_or_pd(_mm256_cmp_pd(cc, zero, _CMP_LE_OQ),
                                   _mm256_and_pd(_mm256_cmp_pd(disc, zero, _CMP_GT_OQ),
                                                 _mm256_cmp_pd(cc, lim, _CMP_LE_OQ))));
    // the survivors packed to the front of each vector and stored at ns (4 lanes always: the
    // arrays have 3 entries of slack), ns advanced by their number: no branch
    const int mask = _mm256_movemask_pd(hit);
    const __m256i perm_d = _mm256_load_si256(reinterpret_cast<const __m256i *>(kPackD[mask]));
    const __m256i perm_i = _mm256_load_si256(reinterpret_cast<const __m256i *>(kPackI[mask]));
    _mm256_storeu_pd(str + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(tr), perm_d)));
    _mm256_storeu_pd(sbb + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(bb), perm_d)));
    _mm256_storeu_pd(scc + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(cc), perm_d)));
    _mm256_storeu_pd(sds + ns,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(disc), perm_d)));
    const __m256i ki =
        _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i *>(idx + q)));
    _mm_storeu_si128(reinterpret_cast<__m128i *>(sel + ns),
                     _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(ki, perm_i)));
    ns += __builtin_popcount(unsigned(mask));
  }
  return ns;
}
#endif

}    // namespace

void PairScan::scan(const Particle *p, int i, int n, double bound, double now, const Fall &g, bool simd,
                    bool slides, const Tails *tails, PairMemo *m)
{
  if (slides) {
    // (all candidates one by one: in the dilute beds where particles slide, cheaper than the
    // screen for the free ones and the others after it: N = 700, v_b = 15.7, 5 % of the
    // instructions)
    scan_slides(p, i, n, bound, now, g, tails, m);
    return;
  }
  if (radii) {    // (no curved motion in a polydisperse bed: Engine::init_common)
    if (p[i].t == now)
      scan_t<true, true>(p, i, n, bound, g.g, simd, m);
    else
      scan_t<false, true>(p, i, n, bound, g.g, simd, m);
    return;
  }
  // right after its collision the particle's state is at now, the latest reference time of all:
  // tr = t_i for every candidate, and the terms advancing it (by exactly 0) can be left out
  if (p[i].t == now)
    scan_t<true>(p, i, n, bound, g, simd, m);
  else
    scan_t<false>(p, i, n, bound, g, simd, m);
}

// Every candidate's pair time in scan order (predict_pair_any; for two free particles the value
// the screen's survivors get, bit for bit), merged into the memo as scan_t merges its survivors;
// a slide search that stopped short of the bound lowers the horizon to where it stopped.
void PairScan::scan_slides(const Particle *p, int i, int n, double bound, double now, const Fall &g,
                           const Tails *tails, PairMemo *m)
{
  const Particle &a = p[i];
  PairMemo r = *m;
  if (bound < r.h) r.h = bound;
  for (int q = 0; q < n; ++q) {
    const int k = idx_[size_t(q)];
    if (k == i || (images && p[k].next == p[i].next)) continue;
    double reached = kInf;
    const double t = tails && (in_tail(a) || in_tail(p[k]))
                         ? tails->pair(i, a, k, p[k], g, now, r.h, &reached)
                         : predict_pair_any(a, p[k], g, r.h, &reached);
    if (!(t < r.h)) {
      if (reached < r.h) r.h = reached;
      continue;
    }
    memo_merge(r, t, images ? p[k].next : k, p[k].count);
  }
  *m = r;
}

template <bool kFresh, bool kPoly>
void PairScan::scan_t(const Particle *p, int i, int n, double bound, double g, bool simd,
                      PairMemo *m)
{
  const Particle &a = p[i];
  const double ra = kPoly ? radii[images ? a.next : i].r : 0.0;
  const double ax = a.x, ay = a.y, az = a.z, avx = a.vx, avy = a.vy, avz = a.vz, at = a.t;
  const double hg = 0.5 * g;
  double *__restrict str = s_[0].data(), *__restrict sbb = s_[1].data();
  double *__restrict scc = s_[2].data(), *__restrict sds = s_[3].data();
  int32_t *__restrict sel = sel_.data();
  int32_t *__restrict idx = idx_.data();
  int ns = 0;
#ifdef GRANVIB_SIMD_SCAN
  if (simd && cpu_has_avx2()) {
    for (int q = n; q < ((n + 3) & ~3); ++q) idx[q] = i;    // padding: the particle itself
    ns = screen_avx2<kFresh, kPoly>(p, a, idx, n, g, bound, str, sbb, scc, sds, sel, radii,
                                    images, ra);
    n = 0;    // the scalar screen below has nothing left to do
  }
#endif
  for (int q = 0; q < n; ++q) {
    const int k = idx[q];
    const Particle &b = p[k];
    const double tb = b.t;
    double tr, dx, dy, dz, dvz;
    if constexpr (kFresh) {    // da = 0: a + v * 0 = a, the same values as below
      tr = at;
      const double db = at - tb;
      dx = (b.x + b.vx * db) - ax;
      dy = (b.y + b.vy * db) - ay;
      dz = (b.z + b.vz * db - hg * db * db) - az;
      dvz = (b.vz - g * db) - avz;
    } else {
      tr = at >= tb ? at : tb;
      const double da = tr - at, db = tr - tb;
      dx = (b.x + b.vx * db) - (ax + avx * da);
      dy = (b.y + b.vy * db) - (ay + avy * da);
      dz = (b.z + b.vz * db - hg * db * db) - (az + avz * da - hg * da * da);
      dvz = (b.vz - g * db) - (avz - g * da);
    }
    const double dvx = b.vx - avx;
    const double dvy = b.vy - avy;
    const double bb = dx * dvx + dy * dvy + dz * dvz;
    double sig2 = 1.0;
    if constexpr (kPoly) {
      const double s = ra + radii[images ? b.next : k].r;
      sig2 = s * s;
    }
    const double cc = dx * dx + dy * dy + dz * dz - sig2;
    const double v2 = dvx * dvx + dvy * dvy + dvz * dvz;
    const double disc = bb * bb - v2 * cc;
    // approaching, and touching by round-off or a real root not certainly beyond the bound
    // (2.000001 (bound - tr)(-b) is inf, never exceeded, for bound = inf); no branches: the
    // values are written, the survivor count advances only for a hit
    const bool hit =
        (bb < 0.0) & ((cc <= 0.0) | ((disc > 0.0) & (cc <= 2.000001 * (bound - tr) * (-bb))));
    str[ns] = tr;
    sbb[ns] = bb;
    scc[ns] = cc;
    sds[ns] = disc;
    sel[ns] = k;
    ns += hit;
  }
  PairMemo r = *m;
  if (bound < r.h) r.h = bound;
  for (int q = 0; q < ns; ++q) {
    const double t = scc[q] <= 0.0 ? str[q] : str[q] + scc[q] / (-sbb[q] + std::sqrt(sds[q]));
    if (!(t < r.h)) continue;
    const int k = sel[q];
    memo_merge(r, t, images ? p[k].next : k, p[k].count);
  }
  *m = r;
}

}    // namespace granvib::edmd
