// The resampler width by width (1 to 16, float and double) against a direct computation: (a)
// every slice sample against the stored spectrum samples weighted by the kernel's closed form
// (no tap polynomial, no vector gather, no mirroring), and (b) the image against a direct 2-D
// inverse DFT of those samples. Views: two oblique ones, one along z whose slice holds the
// Nyquist faces of x and y as interior lines (sampled on both sides: each counted one half),
// and one along z whose faces fall on the image's Nyquist lines (trapezoid weights). Every
// slice holds the origin, whose taps wrap in y and z (the gather's periodic branch).
// Where a sample's taps tie (u - W/2 an integer: every face sample), either of the two
// windows of W taps is accepted. Tolerances are error bounds derived from the precision, the tap
// polynomials' distance from the kernel and the FFT's rounding, not fitted to what the code gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/view/slice_probe.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"
#include "random_geometry.h"

using namespace fvr;

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
using cd = std::complex<double>;

Volume random_volume(unsigned seed) {
  Volume v({10, 9, 8}, {1, 1, 1}, {-3, 2, 1.5});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  for (float& x : v.data) x = u(rng);
  return v;
}

std::vector<ViewRequest> test_views() {
  std::vector<ViewRequest> v(4);
  v[0].direction = {0.3, 1, 0.2};
  v[0].width = 7;
  v[0].height = 6;
  v[1].direction = {-0.7, 0.4, 0.6};
  v[1].up = {0.2, 0, 1};
  v[1].pixel_spacing = 0.8;
  v[1].width = 6;
  v[1].height = 7;
  // Along z, half-voxel pixels: the x and y Nyquist faces cross the slice at k = +-L/4
  v[2].direction = {0, 0, 1};
  v[2].up = {0, 1, 0};
  v[2].pixel_spacing = 0.5;
  v[2].width = 8;
  v[2].height = 8;
  // Along z, one pixel per voxel: the faces are the image's Nyquist lines
  v[3].direction = {0, 0, 1};
  v[3].up = {0, 1, 0};
  v[3].pixel_spacing = 1;
  v[3].width = 10;
  v[3].height = 9;
  return v;
}

// What the resampler's tap weights may differ from the kernel's closed form by, per tap: the
// tap polynomial's distance from the kernel (measured against the closed form on a grid 20
// times finer than the fit's own check, with 2x for what lies between), its evaluation's
// rounding in T (gamma_2d sum |c_p| for |s| <= 1 bounds Horner's scheme and Estrin's, whose
// terms each take at most 2 log2(d) + 3 roundings), and the kernel's slope times the
// rounding of the argument (s is rounded to T; kappa differs by a few ulps between the paths).
template <typename T>
double tap_error(const Kernel& k, double largest_u) {
  const int w = k.width();
  const auto& poly = k.polynomials(std::is_same_v<T, float>);
  const int n = poly.degree + 1;
  double fit = 0, coef_sum = 0;
  for (int t = 0; t < w; ++t) {
    double sum = 0;
    for (int p = 0; p < n; ++p) sum += std::abs(poly.by_tap[t * n + p]);
    coef_sum = std::max(coef_sum, sum);
    for (int i = 0; i <= 4000; ++i) {
      const double s = -1 + 2.0 * i / 4000;
      double v = 0;
      for (int p = n - 1; p >= 0; --p) v = v * s + poly.by_tap[t * n + p];
      fit = std::max(fit, std::abs(v - k(0.5 * (s + 1) + 0.5 * w - 1 - t)));
    }
  }
  double slope = 0;
  if (k.type() != KernelType::nearest) {  // nearest is flat within its tap
    const double h = 1e-6;
    for (int i = 0; i <= 20000; ++i) {
      const double u = -0.5 * w + w * i / 20000.0;
      slope = std::max(slope, std::abs(k(u + h) - k(u - h)) / (2 * h));
    }
    slope *= 1.1;
  }
  const double uT = std::numeric_limits<T>::epsilon() / 2;
  const double ud = std::numeric_limits<double>::epsilon() / 2;
  const double horner = 2 * poly.degree * uT / (1 - 2 * poly.degree * uT) * coef_sum;
  const double argument = slope * (uT + 64 * ud * largest_u);
  return 2 * fit + horner + argument;
}

// Kernel weights of the taps m0 .. m0 + W - 1, m0 = ceil(u - W/2) (Kernel::taps), from the
// closed form.
long exact_taps(const Kernel& k, double u, double* w) {
  const long m0 = static_cast<long>(std::ceil(u - 0.5 * k.width()));
  for (int t = 0; t < k.width(); ++t) w[t] = k(u - static_cast<double>(m0 + t));
  return m0;
}

struct Sample {
  cd value;         // the slice sample, from the closed-form kernel
  double bound;     // max |resampler's sample - value|
  double face = 1;  // its Nyquist-face weight
};

// A view's slice computed directly: S(k) = d1 d2 |det D| s_x s_y s_z exp(2 pi i eta.(p0 - c))
// x face weight x sum_m K(u_x - m_x) K(u_y - m_y) K(u_z - m_z) G(m), u = kappa M, for
// eta = k1 d1 right - k2 d2 up, zero outside the Nyquist box (docs/conventions.md), with a bound
// of the resampler's error at each sample.
template <typename T>
class DirectSlice {
 public:
  DirectSlice(const Spectrum& sp, const View& view, int L1, int L2)
      : sp_(sp), view_(view), L1_(L1), L2_(L2) {
    const auto p = sp.padded_size();
    for (int a = 0; a < 3; ++a) M_[a] = static_cast<long>(p[a]);
    grid_.resize(static_cast<std::size_t>(M_[0] * M_[1] * M_[2]));
    for (long z = 0; z < M_[2]; ++z)
      for (long y = 0; y < M_[1]; ++y)
        for (long x = 0; x < M_[0]; ++x)
          grid_[(z * M_[1] + y) * M_[0] + x] = detail::stored_sample(sp, {x, y, z});
    // The planes m_x = 0 and M_x/2 hold both members of each Hermitian pair; the resampler
    // reads a mirrored sample's taps there from the other member than the direct sum does, and
    // the 3-D FFT left the two conjugate only to its rounding
    for (long x : {0L, M_[0] / 2})
      for (long z = 0; z < M_[2]; ++z)
        for (long y = 0; y < M_[1]; ++y)
          asymmetry_ = std::max(asymmetry_, std::abs(grid(x, y, z) - std::conj(grid(-x, -y, -z))));
    const VolumeGeometry& g = sp.geometry();
    const Vec3 c = g.world({static_cast<double>(g.size[0] / 2), static_cast<double>(g.size[1] / 2),
                            static_cast<double>(g.size[2] / 2)});
    r_ = view.pixel_center(0, 0) - c;
    d1_ = 1 / (L1 * view.pixel_spacing);
    d2_ = 1 / (L2 * view.pixel_spacing);
    const Mat3& D = g.direction;
    voxel_ = std::abs(dot(D.column(0), cross(D.column(1), D.column(2)))) * g.spacing.x *
             g.spacing.y * g.spacing.z;
    delta_ =
        tap_error<T>(sp.kernel(), static_cast<double>(*std::max_element(M_.begin(), M_.end())));
    const int W = sp.kernel().width();
    const double uT = std::numeric_limits<T>::epsilon() / 2;
    // Accumulation in T: three weight products, W terms in y and in z, the interleaved x lanes
    // summed by halving (at most 6 levels), then the phase factors (12 roundings of |S|)
    const int depth = 2 * W + 9;
    gamma_ = depth * uT / (1 - depth * uT);
    phase_rounding_ = 12 * uT;
  }

  double d1() const { return d1_; }
  double d2() const { return d2_; }

  // The sample at (k1, k2). Where v = u - W/2 is an integer (to the rounding of either path)
  // the kernel's W taps are two windows, starting at v and v + 1 (the kernel is not zero at
  // +-W/2), each valid, and the resampler may take either: bit a of `shifted` selects the
  // second on axis a.
  Sample at(long k1, long k2, unsigned shifted = 0) const {
    const VolumeGeometry& g = sp_.geometry();
    const Vec3 eta = (k1 * d1_) * view_.right - (k2 * d2_) * view_.up;
    const Vec3 t = g.direction.transposed() * eta;
    const Vec3 kappa{t.x * g.spacing.x, t.y * g.spacing.y, t.z * g.spacing.z};
    for (int a = 0; a < 3; ++a)
      if (std::abs(kappa[a]) > 0.5 + 1e-6) return {0, 0, 1};
    const int W = sp_.kernel().width();
    double w[3][16];
    long m0[3];
    for (int a = 0; a < 3; ++a) {
      const double u = kappa[a] * static_cast<double>(M_[a]);
      m0[a] = exact_taps(sp_.kernel(), u, w[a]);
      const double v = u - 0.5 * W;
      if (std::abs(v - std::round(v)) < 1e-9) {
        // A tie: windows round(v) (bit clear) and round(v) + 1 (bit set)
        m0[a] = std::lround(v) + static_cast<long>((shifted >> a) & 1);
        for (int t = 0; t < W; ++t) w[a][t] = sp_.kernel()(u - static_cast<double>(m0[a] + t));
      }
    }
    cd sum = 0;
    double mag = 0, perturbed = 0;  // sum |w||G|, sum (|w| + delta)|G|
    double l1[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a)
      for (int t = 0; t < W; ++t) l1[a] += std::abs(w[a][t]) + delta_;
    for (int tz = 0; tz < W; ++tz)
      for (int ty = 0; ty < W; ++ty)
        for (int tx = 0; tx < W; ++tx) {
          const cd G = grid(m0[0] + tx, m0[1] + ty, m0[2] + tz);
          sum += w[0][tx] * w[1][ty] * w[2][tz] * G;
          const double a = std::abs(G);
          mag += std::abs(w[0][tx] * w[1][ty] * w[2][tz]) * a;
          perturbed += (std::abs(w[0][tx]) + delta_) * (std::abs(w[1][ty]) + delta_) *
                       (std::abs(w[2][tz]) + delta_) * a;
        }
    const double face = face_weight(kappa);
    const double weight = d1_ * d2_ * voxel_ * face;
    const double arg = kTwoPi * dot(eta, r_);
    // The phase's argument computed two ways in double: a few ulps of |arg| apart
    const double phase_error = 16 * std::numeric_limits<double>::epsilon() * (std::abs(arg) + 1);
    const double ud = std::numeric_limits<double>::epsilon() / 2;
    const double bound = weight * ((perturbed - mag) + gamma_ * perturbed +
                                   (phase_rounding_ + phase_error + 8 * W * ud) * perturbed +
                                   asymmetry_ * l1[0] * l1[1] * l1[2]);
    return {weight * std::polar(1.0, arg) * sum, bound, face};
  }

  // Bit a set where axis a of the sample sits on a tie between two tap windows.
  unsigned ties(long k1, long k2) const {
    const VolumeGeometry& g = sp_.geometry();
    const Vec3 eta = (k1 * d1_) * view_.right - (k2 * d2_) * view_.up;
    const Vec3 t = g.direction.transposed() * eta;
    const Vec3 kappa{t.x * g.spacing.x, t.y * g.spacing.y, t.z * g.spacing.z};
    unsigned bits = 0;
    for (int a = 0; a < 3; ++a) {
      const double v = kappa[a] * static_cast<double>(M_[a]) - 0.5 * sp_.kernel().width();
      if (std::abs(v - std::round(v)) < 1e-9) bits |= 1u << a;
    }
    return bits;
  }

  // The sample, of all the tap windows the ties allow, closest to `got`.
  Sample closest(long k1, long k2, cd got) const {
    const unsigned tie = ties(k1, k2);
    Sample best = at(k1, k2);
    for (unsigned sub = tie; sub != 0; sub = (sub - 1) & tie) {
      const Sample s = at(k1, k2, sub);
      if (std::abs(s.value - got) < std::abs(best.value - got)) best = s;
    }
    return best;
  }

 private:
  cd grid(long x, long y, long z) const {
    x = ((x % M_[0]) + M_[0]) % M_[0];
    y = ((y % M_[1]) + M_[1]) % M_[1];
    z = ((z % M_[2]) + M_[2]) % M_[2];
    return grid_[(z * M_[1] + y) * M_[0] + x];
  }

  // One half per Nyquist face the sample lies on whose opposite face is another bin of this
  // slice's periodic grid (docs/conventions.md: the two stand for one frequency).
  double face_weight(Vec3 kappa) const {
    const VolumeGeometry& g = sp_.geometry();
    const Mat3 dual = inverse(g.direction).transposed();
    double f = 1;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(std::abs(kappa[a]) - 0.5) > 1e-6) continue;
      const Vec3 shift = (1.0 / g.spacing[a]) * dual.column(a);  // kappa_a changes by 1
      if (std::abs(dot(shift, view_.direction)) > 1e-9 * norm(shift)) continue;
      const double q1 = dot(shift, view_.right) / d1_, q2 = -dot(shift, view_.up) / d2_;
      if (std::abs(q1 - std::round(q1)) > 1e-6 || std::abs(q2 - std::round(q2)) > 1e-6) continue;
      const long i1 = std::lround(q1), i2 = std::lround(q2);
      if (i1 % L1_ != 0 || i2 % L2_ != 0) f *= 0.5;
    }
    return f;
  }

  const Spectrum& sp_;
  const View& view_;
  int L1_, L2_;
  std::array<long, 3> M_{};
  std::vector<cd> grid_;
  Vec3 r_;
  double d1_ = 0, d2_ = 0, voxel_ = 0, delta_ = 0, gamma_ = 0, phase_rounding_ = 0, asymmetry_ = 0;
};

struct WidthCase {
  int width;
  Precision precision;
};

std::string case_name(const testing::TestParamInfo<WidthCase>& info) {
  std::ostringstream name;
  name << "w" << info.param.width << "_" << to_string(info.param.precision);
  return name.str();
}

class Width : public testing::TestWithParam<WidthCase> {};

template <typename T>
void check_width(int width) {
  SpectrumOptions opt = fvr::test_support::lattice_options();
  opt.kernel = width == 1 ? KernelType::nearest : KernelType::kaiser_bessel;
  opt.kernel_width = width;
  opt.oversampling = 2;
  opt.precision = std::is_same_v<T, float> ? Precision::single : Precision::double_;
  opt.threads = 2;
  const Volume vol = random_volume(17 + width);
  const Spectrum sp(vol, opt);
  ASSERT_EQ(sp.settings().width, width);
  const double uT = std::numeric_limits<T>::epsilon() / 2;
  const double uf = std::numeric_limits<float>::epsilon() / 2;
  int faces_halved = 0;
  for (const ViewRequest& req : test_views()) {
    const View view = resolve_view(req, sp.geometry());
    const detail::SliceSamples got = detail::slice_samples(sp, view);
    const int L1 = got.L1, L2 = got.L2, half = L1 / 2 + 1;
    ASSERT_EQ(got.samples.size(), static_cast<std::size_t>(L2) * half);
    const DirectSlice<T> direct(sp, view, L1, L2);
    std::ostringstream trace;
    trace << "view " << view.width << "x" << view.height << " period " << L1 << "x" << L2;
    SCOPED_TRACE(trace.str());

    // (a) Every sample of the Hermitian half; the row j = L2/2 is half of each of the lines
    // k2 = -L2/2 and +L2/2
    std::vector<Sample> truth(got.samples.size());
    double worst_ratio = 0;
    for (int j = 0; j < L2; ++j)
      for (int k1 = 0; k1 < half; ++k1) {
        Sample s;
        const cd g = got.samples[static_cast<std::size_t>(j) * half + k1];
        if (j == L2 / 2) {
          // Half of each line; the tap windows of both chosen together
          const long n = L2 / 2;
          const unsigned tlo = direct.ties(k1, -n), thi = direct.ties(k1, n);
          double best = INFINITY;
          for (unsigned a = tlo;; a = (a - 1) & tlo) {
            for (unsigned b = thi;; b = (b - 1) & thi) {
              const Sample lo = direct.at(k1, -n, a), hi = direct.at(k1, n, b);
              const Sample c{0.5 * (lo.value + hi.value), 0.5 * (lo.bound + hi.bound),
                             std::min(lo.face, hi.face)};
              if (std::abs(c.value - g) < best) {
                best = std::abs(c.value - g);
                s = c;
              }
              if (b == 0) break;
            }
            if (a == 0) break;
          }
        } else {
          s = direct.closest(k1, j < L2 / 2 ? j : j - L2, g);
        }
        truth[static_cast<std::size_t>(j) * half + k1] = s;
        const double err = std::abs(g - s.value);
        if (s.bound == 0)
          ASSERT_EQ(g, cd(0)) << "k1 " << k1 << " row " << j << " (outside the box)";
        else
          ASSERT_LE(err, s.bound) << "k1 " << k1 << " row " << j << " value " << s.value;
        if (s.bound > 0) worst_ratio = std::max(worst_ratio, err / s.bound);
      }
    testing::Test::RecordProperty("worst_sample_error_over_bound", std::to_string(worst_ratio));

    // Only the face view's slice crosses Nyquist faces as interior lines (k = +-L/4)
    long halved = 0;
    for (const Sample& s : truth) halved += s.face < 1 && s.value != cd(0);
    if (req.pixel_spacing == 0.5) {
      EXPECT_EQ(L1 % 4, 0);
      EXPECT_GT(halved, 0);
      ++faces_halved;
    } else {
      EXPECT_EQ(halved, 0);
    }

    // (b) The image against the direct 2-D inverse DFT of the direct samples: Hermitian half
    // (columns 0 < k1 < L1/2 twice), the image's Nyquist column and row the trapezoid's halves
    const Image img = sp.project(view);
    double sum_bounds = 0, energy = 0, sum_abs = 0;
    for (int j = 0; j < L2; ++j)
      for (int k1 = 0; k1 < half; ++k1) {
        const double c = (k1 == 0 || 2 * k1 == L1) ? 1 : 2;
        const Sample& s = truth[static_cast<std::size_t>(j) * half + k1];
        sum_bounds += c * s.bound;
        energy += c * std::norm(s.value);
        sum_abs += c * std::abs(s.value);
      }
    // FFT rounding (Higham, Accuracy and Stability, thm 24.2): |error|_2 <= log2(N) eta |y|_2,
    // eta ~ 7u for radix 2 (10u allowed for FFTW's mixed-radix codelets), |y|_2 = sqrt(N) |x|_2
    const double N = static_cast<double>(L1) * L2;
    const double fft = std::ceil(std::log2(N)) * 10 * uT * std::sqrt(N * energy);
    double peak = 0;
    for (float p : img.pixels) peak = std::max(peak, static_cast<double>(std::abs(p)));
    // ... and the rounding of the image to float and of the direct sum itself (N terms)
    const double ud = std::numeric_limits<double>::epsilon() / 2;
    const double bound = sum_bounds + fft + 2 * uf * peak + 2 * N * ud * sum_abs;
    double worst = 0;
    for (int b = 0; b < view.height; ++b)
      for (int a = 0; a < view.width; ++a) {
        double pixel = 0;
        for (int j = 0; j < L2; ++j) {
          const long k2 = j < L2 / 2 ? j : j - L2;
          for (int k1 = 0; k1 < half; ++k1) {
            const double c = (k1 == 0 || 2 * k1 == L1) ? 1 : 2;
            const Sample& s = truth[static_cast<std::size_t>(j) * half + k1];
            if (s.value == cd(0)) continue;
            const double theta =
                kTwoPi * (static_cast<double>(k1) * a / L1 + static_cast<double>(k2) * b / L2);
            pixel += c * (s.value * std::polar(1.0, theta)).real();
          }
        }
        worst = std::max(worst, std::abs(pixel - img.at(a, b)));
      }
    EXPECT_LE(worst, bound) << "peak " << peak;
    EXPECT_GT(peak, 0);
  }
  EXPECT_EQ(faces_halved, 1);
}

}  // namespace

TEST_P(Width, SamplesAndImageMatchDirectComputation) {
  if (GetParam().precision == Precision::single)
    check_width<float>(GetParam().width);
  else
    check_width<double>(GetParam().width);
}

std::vector<WidthCase> all_widths() {
  std::vector<WidthCase> v;
  for (int w = 1; w <= 16; ++w)
    for (Precision p : {Precision::single, Precision::double_}) v.push_back({w, p});
  return v;
}

INSTANTIATE_TEST_SUITE_P(EveryWidth, Width, testing::ValuesIn(all_widths()), case_name);
