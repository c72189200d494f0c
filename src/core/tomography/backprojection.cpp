// Backprojection: the projection's steps transposed and taken in reverse. Per view: the image
// zero-extended to the slice's period, its real-to-complex 2-D transform (the adjoint of the
// complex-to-real one, which counts the columns 0 < k1 < L1/2 twice), each slice sample's
// forward factor conjugated, the kernel's spread onto the half spectrum. Once: the ghost
// columns folded back, the centring phase undone, the adjoint of the 3-D real-to-complex
// transform (a complex-to-real one with the columns 0 < m_x < M_x/2 halved), the crop and the
// premultiplication.
#include "fvr/backprojection.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>

#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/threads.h"
#include "tomography/backprojection_grid.h"
#include "tomography/spread.h"
#include "util/fft_plans.h"
#include "util/instantiate.h"
#include "view/quadrature/image_transform.h"
#include "view/quadrature/quadrature_view.h"

namespace fvr {

namespace detail {

void check_grid(const VolumeGeometry& g) {
  for (int a = 0; a < 3; ++a) {
    if (g.size[a] <= 0)
      throw UsageError("the grid has an empty axis (size " + std::to_string(g.size[a]) + ")");
    if (!(g.spacing[a] > 0) || !std::isfinite(g.spacing[a]))
      throw UsageError("the grid's spacing must be positive and finite");
  }
  const double det = determinant(g.direction);
  if (!std::isfinite(det) || std::abs(det) < 1e-6)
    throw UsageError("the grid's direction matrix is singular");
}

template <typename T>
AdjointGrid<T>::AdjointGrid(const TransformPlan& p) : plan(p) {
  const VolumeGeometry& g = plan.geometry;
  const Settings& s = plan.settings;
  const std::size_t limit = plan.memory_limit;
  // the spectrum, then the volume it is finished into
  require_memory(Spectrum::estimate_bytes(g.size, s) + 8.0 * static_cast<double>(g.voxel_count()),
                 limit,
                 "the " + to_string(s.precision) + " spectrum of the " + std::to_string(g.size[0]) +
                     "x" + std::to_string(g.size[1]) + "x" + std::to_string(g.size[2]) + " grid");
  layout_grid(grid, g.size, s);
  const long Mz = grid.padded[2], per_z = grid.padded[1] * grid.row;
  parallel_for(Mz, plan.threads, [&](std::int64_t z0, std::int64_t z1) {
    std::fill(grid.data.data() + z0 * per_z, grid.data.data() + z1 * per_z, std::complex<T>(0));
  });
}

template <typename T>
SliceGrid AdjointGrid<T>::slice(const View& view) const {
  return view_slice(plan.geometry, grid.centre, view, ProjectOptions{}, plan.settings.period,
                    plan.memory_limit, [](const std::array<int, 2>& L) {
                      const double half = (L[0] / 2 + 1.0) * L[1] * sizeof(std::complex<T>);
                      const double plane = static_cast<double>(L[0]) * L[1] * sizeof(T);
                      // the half slice, the real plane and the samples' list
                      return half + plane + half / sizeof(std::complex<T>) * sizeof(SliceSample);
                    });
}

template <typename T>
template <typename S>
void AdjointGrid<T>::image_spectrum(const SliceGrid& s, const View& view, const S* pixels,
                                    FftwArray<std::complex<T>>& half) {
  const std::size_t L1 = s.L1, L2 = s.L2;
  FftwArray<T> plane(L1 * L2);
  std::fill(plane.data(), plane.data() + L1 * L2, T(0));
  for (int b = 0; b < view.height; ++b)
    for (int a = 0; a < view.width; ++a)
      plane[b * L1 + a] = static_cast<T>(pixels[static_cast<std::size_t>(b) * view.width + a]);
  half = FftwArray<std::complex<T>>(L2 * (L1 / 2 + 1));
  fft_plan<T>(FftKind::r2c_2d, s.L2, s.L1)->execute_r2c(plane.data(), half.data(), plan.threads);
}

template <typename T>
void AdjointGrid<T>::spread_all(const std::vector<SliceSample>& samples,
                                const std::vector<std::complex<T>>& values, SpectrumGrid<T>* second,
                                const std::vector<T>* density) {
  const long Mz = grid.padded[2];
  const int chunks = std::max(1, std::min<int>(plan.threads, static_cast<int>(Mz)));
  parallel_for(chunks, plan.threads, [&](std::int64_t c0, std::int64_t c1) {
    for (std::int64_t c = c0; c < c1; ++c)
      spread(grid, plan.kernel, samples, values.data(), Mz * c / chunks, Mz * (c + 1) / chunks,
             second, density ? density->data() : nullptr);
  });
}

template <typename T>
template <typename S>
void AdjointGrid<T>::add_adjoint(const View& view, const S* pixels, const Ctf& ctf,
                                 int derivative) {
  if (ctf.enabled && plan.settings.quadrature != Quadrature::gauss)
    throw UsageError("the CTF acts on the Gauss rule's nodes; not with --quadrature lattice");
  if (plan.settings.quadrature == Quadrature::gauss) {
    ProjectOptions options;
    options.ctf = ctf;
    options.derivative = derivative;
    // The transpose of quadrature_image on the same nodes
    const QuadratureBudget budget = quadrature_budget(plan.tolerance, sizeof(T) == 4);
    // The nodes, values and samples kept between views (fresh pages for each view cost more
    // than filling them), by reference: a lambda run by another thread would find its own
    thread_local ViewNodes kept_nodes;
    thread_local std::vector<std::complex<T>> kept_values;
    thread_local std::vector<SliceSample> kept_samples;
    ViewNodes& nodes = kept_nodes;
    view_nodes(plan.geometry, grid.centre, view, options, budget,
               sizeof(std::complex<T>) + sizeof(SliceSample),
               ImageTransform<T>::bytes(view.width, view.height, budget.image, plan.threads),
               plan.memory_limit, plan.threads, nodes);
    std::vector<std::complex<T>>& values = kept_values;
    // Phase flipping is its own transpose: flipped first, then the CTF's transpose
    std::vector<S> flipped;
    if (ctf.enabled && ctf.phase_flipped) {
      flipped.assign(pixels, pixels + static_cast<std::size_t>(view.width) * view.height);
      phase_flip(ctf, view.width, view.height, view.pixel_spacing, flipped.data());
      pixels = flipped.data();
    }
    quadrature_adjoint<T>(nodes, view, budget, pixels, plan.threads, values);
    std::vector<SliceSample>& samples = kept_samples;
    samples.resize(nodes.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const bool mirrored = nodes.kappa[i].x < 0;
      samples[i] = SliceSample{
          mirrored ? -nodes.kappa[i] : nodes.kappa[i], mirrored, 0, 0, 0, nodes.factor[i], 1, 1};
    }
    spread_all(samples, values);
    if (trim_kept(nodes, sizeof(SliceSample) + sizeof(std::complex<T>))) {
      values = {};
      samples = {};
    }
    return;
  }
  const SliceGrid s = slice(view);
  FftwArray<std::complex<T>> half;
  image_spectrum(s, view, pixels, half);
  const std::vector<SliceSample> samples = slice_sample_list(s, plan.threads);
  std::vector<std::complex<T>> values(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const SliceSample& q = samples[i];
    // The complex-to-real transform counts the columns 0 < k1 < L1/2 twice (k1 and -k1)
    const T twice = q.k1 == 0 || q.k1 == s.L1 / 2 ? T(1) : T(2);
    std::complex<T> v = std::complex<T>(std::conj(q.factor)) * (twice * half[q.index]);
    values[i] = q.mirrored ? std::conj(v) : v;
  }
  spread_all(samples, values);
}

template <typename T>
template <typename Out>
void AdjointGrid<T>::finish(Out* out, bool adjoint, bool fold) {
  if (fold) fold_ghosts(grid, plan.threads);
  const long Mx = grid.padded[0], My = grid.padded[1], Mz = grid.padded[2];
  // Undo the centring phase. The complex-to-real transform counts the columns 0 < m_x < M_x/2
  // twice (m_x and -m_x) and takes the Hermitian part of the columns 0 and M_x/2: the adjoint
  // of the real-to-complex transform halves the former; the inverse of a spectrum whose
  // columns 0 and M_x/2 hold only the samples spread there from kappa_x >= 0 (their mirrors
  // went to -m) doubles the latter.
  const auto ramp = centre_ramps(grid.padded, grid.centre);
  parallel_for(Mz, plan.threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < My; ++y) {
        const std::complex<double> ryz = std::conj(ramp[1][y] * ramp[2][z]);
        std::complex<T>* row = grid.at(0, y, z);
        for (long x = 0; x <= Mx / 2; ++x) {
          const bool edge = x == 0 || x == Mx / 2;
          const double h = adjoint ? (edge ? 1.0 : 0.5) : (edge ? 2.0 : 1.0);
          row[x] = std::complex<T>(std::complex<double>(row[x]) * ryz * std::conj(ramp[0][x]) * h);
        }
      }
  });
  {
    const int n[3] = {static_cast<int>(Mz), static_cast<int>(My), static_cast<int>(Mx)};
    const int embed_cplx[3] = {n[0], n[1], static_cast<int>(grid.row)};
    const int embed_real[3] = {n[0], n[1], static_cast<int>(2 * grid.row)};
    T* real = reinterpret_cast<T*>(grid.at(0, 0, 0));
    const Plan<T> transform("the 3-D transform", [&] {
      return Fftw<T>::c2r_3d_inplace(n, embed_cplx, embed_real, grid.at(0, 0, 0), real);
    });
    transform.execute(plan.threads);
  }
  // Crop and plan.premultiply (the spatial response on the same voxel positions as the forward)
  std::array<std::vector<double>, 3> inv;
  for (int a = 0; a < 3; ++a) {
    inv[a].resize(plan.geometry.size[a]);
    for (long i = 0; i < plan.geometry.size[a]; ++i)
      inv[a][i] =
          plan.premultiply
              ? 1.0 / plan.kernel.spatial(static_cast<double>(i - grid.centre[a]) / grid.padded[a])
              : 1.0 / plan.kernel.spatial(0);
  }
  const long nx = plan.geometry.size[0], ny = plan.geometry.size[1];
  parallel_for(plan.geometry.size[2], plan.threads, [&](std::int64_t z0, std::int64_t z1) {
    for (long z = z0; z < z1; ++z)
      for (long y = 0; y < ny; ++y) {
        const T* src = reinterpret_cast<const T*>(grid.at(0, y, z));
        Out* dst = out + (z * ny + y) * nx;
        const double wyz = inv[1][y] * inv[2][z] * output_scale;
        for (long x = 0; x < nx; ++x) dst[x] = static_cast<Out>(src[x] * wyz * inv[0][x]);
      }
  });
  grid.data = HugeArray<std::complex<T>>();
}

#define FVR_ADJOINT_GRID(T)                                                                        \
  template struct AdjointGrid<T>;                                                                  \
  template void AdjointGrid<T>::add_adjoint<float>(const View&, const float*, const Ctf&, int);    \
  template void AdjointGrid<T>::add_adjoint<double>(const View&, const double*, const Ctf&, int);  \
  template void AdjointGrid<T>::image_spectrum<float>(const SliceGrid&, const View&, const float*, \
                                                      FftwArray<std::complex<T>>&);                \
  template void AdjointGrid<T>::image_spectrum<double>(                                            \
      const SliceGrid&, const View&, const double*, FftwArray<std::complex<T>>&);                  \
  template void AdjointGrid<T>::finish<float>(float*, bool, bool);                                 \
  template void AdjointGrid<T>::finish<double>(double*, bool, bool);
FVR_FOR_EACH_PRECISION(FVR_ADJOINT_GRID)
#undef FVR_ADJOINT_GRID

}  // namespace detail

struct Backprojection::Impl {
  std::variant<std::unique_ptr<detail::AdjointGrid<float>>,
               std::unique_ptr<detail::AdjointGrid<double>>>
      grid;
  VolumeGeometry geometry;
  Settings settings;
  std::size_t added = 0;
  bool finished = false;
};

Backprojection::Backprojection(const VolumeGeometry& grid, const SpectrumOptions& options)
    : impl_(std::make_unique<Impl>()) {
  detail::check_grid(grid);
  if (options.transform != Transform::fourier)
    throw UsageError("back-projection works on the Fourier spectrum only");
  const detail::TransformPlan plan(grid, options);
  impl_->geometry = grid;
  impl_->settings = plan.settings;
  if (plan.single())
    impl_->grid = std::make_unique<detail::AdjointGrid<float>>(plan);
  else
    impl_->grid = std::make_unique<detail::AdjointGrid<double>>(plan);
}

Backprojection::~Backprojection() = default;
Backprojection::Backprojection(Backprojection&&) noexcept = default;
Backprojection& Backprojection::operator=(Backprojection&&) noexcept = default;

namespace {

template <typename S>
void check_pixels(const S* pixels, std::size_t n) {
  const std::size_t bad = static_cast<std::size_t>(
      std::count_if(pixels, pixels + n, [](S p) { return !std::isfinite(p); }));
  if (bad > 0) throw Error("the image has " + std::to_string(bad) + " NaN or infinite pixels");
}

}  // namespace

void Backprojection::add(const View& view, const Image& image, const Ctf& ctf) {
  if (image.width != view.width || image.height != view.height)
    throw UsageError("the image is " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + " but its view is " +
                     std::to_string(view.width) + "x" + std::to_string(view.height));
  if (image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw UsageError("the image's pixels do not match its size");
  if (impl_->finished) throw Error("the back-projection is finished");
  check_pixels(image.pixels.data(), image.pixels.size());
  std::visit([&](auto& g) { g->add_adjoint(view, image.pixels.data(), ctf); }, impl_->grid);
  ++impl_->added;
}

void Backprojection::add(const View& view, std::span<const double> pixels, const Ctf& ctf) {
  if (impl_->finished) throw Error("the back-projection is finished");
  if (view.width <= 0 || view.height <= 0) throw UsageError("image size must be at least 1x1");
  const std::size_t n = static_cast<std::size_t>(view.width) * view.height;
  if (pixels.size() != n)
    throw UsageError(std::to_string(pixels.size()) + " pixels for a " + std::to_string(view.width) +
                     "x" + std::to_string(view.height) + " view");
  check_pixels(pixels.data(), n);
  std::visit([&](auto& g) { g->add_adjoint(view, pixels.data(), ctf); }, impl_->grid);
  ++impl_->added;
}

void Backprojection::add(const std::vector<View>& views, const std::vector<Image>& images) {
  if (views.size() != images.size())
    throw UsageError(std::to_string(images.size()) + " images for " + std::to_string(views.size()) +
                     " views");
  for (std::size_t i = 0; i < views.size(); ++i) add(views[i], images[i]);
}

Volume Backprojection::finish() {
  if (impl_->finished) throw Error("the back-projection is finished");
  const VolumeGeometry& g = impl_->geometry;
  Volume v(g.size, g.spacing, g.origin, g.direction);
  std::visit([&](auto& grid) { grid->finish(v.data.data(), true); }, impl_->grid);
  impl_->finished = true;
  return v;
}

std::vector<double> Backprojection::finish_double() {
  if (impl_->finished) throw Error("the back-projection is finished");
  std::vector<double> out(static_cast<std::size_t>(impl_->geometry.voxel_count()));
  std::visit([&](auto& grid) { grid->finish(out.data(), true); }, impl_->grid);
  impl_->finished = true;
  return out;
}

const VolumeGeometry& Backprojection::geometry() const {
  return impl_->geometry;
}
const Settings& Backprojection::settings() const {
  return impl_->settings;
}
std::size_t Backprojection::views_added() const {
  return impl_->added;
}
std::size_t Backprojection::bytes() const {
  return std::visit([](const auto& g) { return g->grid.data.size() * sizeof(g->grid.data[0]); },
                    impl_->grid);
}

}  // namespace fvr
