// ISO 8608 random road profiles (road.hpp): the spectrum, the synthesis, and the cache that
// lets every Road of one spec share its profile.
#include <complex>
#include <map>
#include <mutex>
#include <numbers>
#include <tuple>
#include <unsupported/Eigen/FFT>

#include "suspftc/model/road.hpp"
#include "suspftc/util/require.hpp"
#include "suspftc/util/splitmix64.hpp"

namespace suspftc {
namespace {

constexpr double kReferenceWavenumber_cycle_m = 0.1;  // n0 of ISO 8608
// The largest profile a spec may ask for: 2^24 samples, 128 MiB per track.
constexpr double kMaxSamples = 16777216.0;

void validate(const RandomRoad& r) {
  require_positive("road.speed_m_s", r.speed_m_s);
  require_in_range("road.left_right_correlation", r.left_right_correlation, -1.0, 1.0);
  require_positive("road.spacing_m", r.spacing_m);
  require_positive("road.length_m", r.length_m);
  require_positive("road.min_wavenumber_cycle_m", r.min_wavenumber_cycle_m);
  require(r.max_wavenumber_cycle_m > r.min_wavenumber_cycle_m, "road.max_wavenumber_cycle_m",
          r.max_wavenumber_cycle_m, "a finite number above road.min_wavenumber_cycle_m");
  // Sampling: the shortest wavelength must be resolved, with 4 samples at least (Nyquist
  // is 2; Catmull-Rom loses 10 % of the amplitude at 4, 0.3 % at 14).
  require(r.spacing_m <= 0.25 / r.max_wavenumber_cycle_m, "road.spacing_m", r.spacing_m,
          "at most a quarter of the shortest wavelength, 1 / (4 road.max_wavenumber_cycle_m)");
  const double samples = std::round(r.length_m / r.spacing_m);
  require(samples >= 16.0 && samples <= kMaxSamples, "road.length_m", r.length_m,
          "between 16 and 2^24 samples of road.spacing_m");
  // The period's lowest harmonic, 1 / length, must lie below the band: otherwise the band's
  // long waves are missing from the profile.
  require(r.min_wavenumber_cycle_m >= 1.0 / r.length_m, "road.min_wavenumber_cycle_m",
          r.min_wavenumber_cycle_m, "at least 1 / road.length_m (the profile's period)");
}

// One track: sum over the band of sqrt(2 G_d(n_k) dn) cos(2 pi n_k x + phi_k), by an inverse
// FFT. Eigen's inverse divides by N and returns a real signal for a Hermitian spectrum, so
// bin k holds (N / 2) A_k e^(i phi_k) and bin N - k its conjugate.
std::vector<double> synthesise_track(const RandomRoad& r, std::size_t n, std::uint64_t& rng) {
  const double length_m = static_cast<double>(n) * r.spacing_m;
  const double dn = 1.0 / length_m;
  const double g0 = iso8608_reference_psd_m3(r.road_class);
  std::vector<std::complex<double>> spectrum(n, {0.0, 0.0});
  for (std::size_t k = 1; k < n / 2; ++k) {
    // A phase for every bin, in or out of the band: the profile of a band depends only on the
    // band's own bins, and the same seed gives the same phases whatever the band.
    const double phase = 2.0 * std::numbers::pi * uniform01(rng);
    const double nk = static_cast<double>(k) * dn;
    if (nk < r.min_wavenumber_cycle_m || nk > r.max_wavenumber_cycle_m) continue;
    const double ratio = nk / kReferenceWavenumber_cycle_m;
    const double amplitude_m = std::sqrt(2.0 * g0 / (ratio * ratio) * dn);
    spectrum[k] = std::polar(0.5 * static_cast<double>(n) * amplitude_m, phase);
    spectrum[n - k] = std::conj(spectrum[k]);
  }
  Eigen::FFT<double> fft;
  std::vector<double> track;
  fft.inv(track, spectrum);
  return track;
}

std::shared_ptr<const RoadProfile> make_profile(const RandomRoad& r) {
  const auto n = static_cast<std::size_t>(std::round(r.length_m / r.spacing_m));
  // Each track its own stream, derived from the seed: the right track, then the
  // independent part of the left.
  std::uint64_t rng_right = r.seed ^ 0x6A09E667F3BCC908ull;
  std::uint64_t rng_other = r.seed ^ 0xBB67AE8584CAA73Bull;
  auto p = std::make_shared<RoadProfile>();
  p->spacing_m = r.spacing_m;
  p->right_m = synthesise_track(r, n, rng_right);
  std::vector<double> other = synthesise_track(r, n, rng_other);
  const double rho = r.left_right_correlation;
  const double independent = std::sqrt(std::max(0.0, 1.0 - rho * rho));
  p->left_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) p->left_m[i] = rho * p->right_m[i] + independent * other[i];
  return p;
}

}  // namespace

double iso8608_reference_psd_m3(IsoRoadClass c) {
  return 16e-6 * std::pow(4.0, static_cast<int>(c));
}

std::shared_ptr<const RoadProfile> iso8608_profile(const RandomRoad& spec) {
  validate(spec);
  // Profiles in use are kept by key; one that no Road holds any more is made again if asked.
  using Key = std::tuple<int, std::uint64_t, double, double, double, double, double>;
  static std::mutex mutex;
  static std::map<Key, std::weak_ptr<const RoadProfile>> cache;
  const Key key{static_cast<int>(spec.road_class),
                spec.seed,
                spec.left_right_correlation,
                spec.length_m,
                spec.spacing_m,
                spec.min_wavenumber_cycle_m,
                spec.max_wavenumber_cycle_m};
  std::lock_guard<std::mutex> lock(mutex);
  for (auto it = cache.begin(); it != cache.end();) {
    it = it->second.expired() ? cache.erase(it) : std::next(it);
  }
  if (auto found = cache.find(key); found != cache.end()) {
    if (auto p = found->second.lock()) return p;
  }
  auto p = make_profile(spec);
  cache[key] = p;
  return p;
}

}  // namespace suspftc
