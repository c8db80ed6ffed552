// `vmst bench analysis`: vmst's segmentation and linking against scikit-image + scipy on the
// same synthetic volume, in one run, with the accuracy of each against the known truth.
// trackpy is not packaged in Debian, so its linking rate is quoted from the reference notes.
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "subcommands.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/track.h"
#include "vmst/analysis/truth.h"
#include "vmst/instrument/cli.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vmst::cli {
namespace {

using analysis::Volume;
constexpr double kVoxel = 2.2e-6;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU time of the whole process (all threads) [s]: on the shared machine the wall clock of a
// one-thread run is mostly waiting for a core, its CPU time is the work.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Peak resident set since the last reset_peak_rss() (VmHWM; Linux resets it on "5" written to
// clear_refs), so the packing and rendering before the measurement do not count.
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}

double peak_rss_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) * 1024.0;
  return 0.0;
}

double current_rss_bytes() {
  std::ifstream statm("/proc/self/statm");
  double pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * double(sysconf(_SC_PAGESIZE));
}

// NumPy .npy (version 1.0), C order.
void write_npy(const std::string& path, const void* data, std::size_t bytes, const char* descr,
               const std::string& shape) {
  std::string header =
      "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': (" + shape + "), }";
  while ((10 + header.size() + 1) % 64) header += ' ';
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  const unsigned char magic[8] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0};
  out.write(reinterpret_cast<const char*>(magic), 8);
  const std::uint16_t length = static_cast<std::uint16_t>(header.size());
  out.write(reinterpret_cast<const char*>(&length), 2);
  out << header;
  out.write(static_cast<const char*>(data), std::streamsize(bytes));
  if (!out) throw std::runtime_error(path + ": write failed");
}

// The peer pipeline of the reference notes (section 4.1): gaussian, FFT correlation with a
// partial-volume ball, peak_local_max, mid-grey binary, EDT, watershed(-EDT), grey-weighted
// centre of mass; matching to truth by mutual nearest neighbour within d/2. One thread.
constexpr const char* kPeerScript = R"PY(
import json, sys, time
import numpy as np
from scipy import ndimage, signal, spatial
from skimage import feature, segmentation
vol = np.load(sys.argv[1]); truth = np.load(sys.argv[2])
d, bg, fg = float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
t = {}
def timed(name, f):
    t0 = time.perf_counter(); out = f(); t[name] = time.perf_counter() - t0; return out
smooth = timed('gaussian', lambda: ndimage.gaussian_filter(vol, 1.0))
r = d / 2; n = int(np.ceil(r)) + 1; g = np.arange(-n, n + 1)
X, Y, Z = np.meshgrid(g, g, g, indexing='ij')
ball = np.clip(r + 0.5 - np.sqrt(X * X + Y * Y + Z * Z), 0, 1).astype(np.float32); ball /= ball.sum()
conv = timed('fft_correlation', lambda: signal.fftconvolve(vol, ball, mode='same'))
peaks = timed('peak_local_max', lambda: feature.peak_local_max(conv, min_distance=6,
              threshold_abs=bg + 0.5 * 0.82 * (fg - bg), exclude_border=False))
binary = smooth > bg + 0.5 * (fg - bg)
edt = timed('edt', lambda: ndimage.distance_transform_edt(binary))
markers = np.zeros(vol.shape, np.int32); markers[tuple(peaks.T)] = np.arange(1, len(peaks) + 1)
labels = timed('watershed', lambda: segmentation.watershed(-edt, markers, mask=binary))
com = timed('center_of_mass', lambda: np.array(ndimage.center_of_mass(vol - bg, labels, np.arange(1, len(peaks) + 1))))
found = com[:, ::-1]  # (z, y, x) -> (x, y, z)
a, b = spatial.cKDTree(truth), spatial.cKDTree(found)
dt, it = b.query(truth); df, jf = a.query(found)
match = [(i, j) for i, j in enumerate(it) if dt[i] <= d / 2 and jf[j] == i]
err = np.array([found[j] - truth[i] for i, j in match])
total = sum(t.values())
print(json.dumps({'seconds': total, 'stages': t, 'voxels_per_s': vol.size / total,
                  'recall': len(match) / len(truth), 'precision': len(match) / len(found),
                  'rms_voxel': np.sqrt((err ** 2).mean(axis=0)).tolist(), 'bias_voxel': err.mean(axis=0).tolist()}))
)PY";

std::string run_peer(const Volume& v, const analysis::ParticleTable& truth, double d,
                     const std::filesystem::path& dir) {
  const std::string vol = (dir / "volume.npy").string(), tru = (dir / "truth.npy").string(),
                    py = (dir / "peer.py").string();
  write_npy(vol, v.data.data(), v.data.size() * sizeof(float), "<f4",
            std::to_string(v.dims[2]) + ", " + std::to_string(v.dims[1]) + ", " + std::to_string(v.dims[0]));
  std::vector<double> xyz;
  for (std::size_t i = 0; i < truth.size(); ++i)
    for (double c : {truth.x[i], truth.y[i], truth.z[i]}) xyz.push_back(c / kVoxel);
  write_npy(tru, xyz.data(), xyz.size() * sizeof(double), "<f8", std::to_string(truth.size()) + ", 3");
  std::ofstream(py) << kPeerScript;
  const std::string command = "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 /usr/bin/python3 " + py + " " + vol +
                              " " + tru + " " + std::to_string(d) + " 0.2 1.0 2>&1";
  std::string output;
  if (std::FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[4096];
    while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
    if (pclose(pipe) != 0)
      output = "{\"error\": \"scikit-image pipeline failed (python3-skimage installed?)\"}";
  }
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (output.empty() || output.front() != '{') output = "{\"error\": \"no result from /usr/bin/python3\"}";
  return output;
}

struct SegmentRun {
  double seconds = 0, cpu_seconds = 0;  // of the fastest run (wall clock)
  analysis::DetectionScore score;
};

SegmentRun run_segment(const Volume& v, const analysis::ParticleTable& truth, double d, int threads,
                       long repeats) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  analysis::SegmentParams p;
  p.particle_diameter = d * kVoxel;
  p.psf_sigma = kVoxel;
  SegmentRun best;
  best.seconds = 1e300;
  for (long repeat = 0; repeat < repeats; ++repeat) {  // the fastest run: the machine is shared
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_seconds();
    const analysis::Segmentation seg = analysis::segment(v, p);
    const double s = seconds_since(t0), c = process_cpu_seconds() - c0;
    if (s < best.seconds)
      best.seconds = s, best.cpu_seconds = c,
      best.score = analysis::score_detection(truth, seg.particles, 0.5 * d * kVoxel);
  }
  return best;
}

std::string detection_json(const analysis::DetectionScore& s) {
  char text[512];
  std::snprintf(text, sizeof text,
                "\"recall\": %.6f, \"precision\": %.6f, \"rms_voxel\": [%.4f, %.4f, %.4f], \"bias_voxel\": "
                "[%.4f, %.4f, %.4f], "
                "\"diameter_bias_voxel\": %.4f",
                s.recall, s.precision, s.rms[0] / kVoxel, s.rms[1] / kVoxel, s.rms[2] / kVoxel,
                s.bias[0] / kVoxel, s.bias[1] / kVoxel, s.bias[2] / kVoxel, s.diameter_bias / kVoxel);
  return text;
}

}  // namespace

int run_bench_analysis(std::span<const std::string> args) {
  Options options("bench analysis", "segmentation and linking: vmst vs scikit-image + scipy (trackpy quoted)",
                  args);
  const bool json = options.flag("json", "print one JSON object");
  const long edge = options.integer_or("size", 200, "edge of the cubic synthetic volume [voxels]");
  const double phi = options.number_or("phi", 0.36, "packing fraction of the synthetic spheres");
  const double cnr = options.number_or("cnr", 8.0, "contrast-to-noise ratio");
  const long particles = options.integer_or("particles", 100000, "particles per frame for linking");
  const long repeats =
      options.integer_or("repeats", 2, "segmentation runs per thread count (the fastest counts)");
  const bool peer =
      !options.flag("no-peer", "skip the scikit-image pipeline (e.g. for the 512^3 memory figure)");
  if (!options.finish()) return 0;
  if (edge < 32 || phi <= 0 || phi > 0.6 || cnr <= 0 || particles < 1000 || repeats < 1)
    throw UsageError("bench analysis: bad option value");
  const int threads = std::max(1, [] {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
  }());

  // Synthetic volume: 14-voxel spheres, PSF 1 voxel, walled box (reference scenario A/B).
  constexpr double d = 14.0;
  const double usable = double(edge) - 1 - 6.0;
  const int count = int(phi * usable * usable * usable / (std::numbers::pi / 6 * d * d * d));
  if (!json) std::fprintf(stderr, "bench analysis: packing %d spheres in %ld^3 voxels...\n", count, edge);
  const auto spheres =
      analysis::synthetic::pack_box({double(edge), double(edge), double(edge)}, d, count, 3.0, 17);
  analysis::synthetic::Imaging im;
  im.cnr = cnr;
  const Volume v = analysis::synthetic::render(
      spheres, {std::size_t(edge), std::size_t(edge), std::size_t(edge)}, kVoxel, im);
  const analysis::ParticleTable truth = analysis::synthetic::to_table(spheres, kVoxel);
  const double rss_before = current_rss_bytes();
  reset_peak_rss();

  // Peak memory of the first (single-thread) segmentation alone: later runs start from a heap
  // the earlier ones left fragmented.
  const SegmentRun one = run_segment(v, truth, d, 1, repeats);
  const double extra_bytes_per_voxel = (peak_rss_bytes() - rss_before) / double(v.size());
  const SegmentRun two = threads > 1 ? run_segment(v, truth, d, 2, repeats) : one;

  // Linking: a relaxed-lattice packing with Gaussian steps of 0.14 d per axis, R = 0.5 d.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> jitter(0.0, 0.05 * d), step(0.0, 0.14 * d);
  analysis::ParticleTable a, b;
  const long side = long(std::ceil(std::cbrt(double(particles))));
  for (long i = 0; i < particles; ++i) {
    const double x = double(i % side) * d + jitter(rng), y = double((i / side) % side) * d + jitter(rng),
                 z = double(i / (side * side)) * d + jitter(rng);
    for (analysis::ParticleTable* t : {&a, &b})
      t->id.push_back(i), t->radius.push_back(0.5 * d), t->material.push_back(0);
    a.x.push_back(x), a.y.push_back(y), a.z.push_back(z);
    b.x.push_back(x + step(rng)), b.y.push_back(y + step(rng)), b.z.push_back(z + step(rng));
  }
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  double link_seconds = 1e300;
  analysis::Links links;
  for (int repeat = 0; repeat < 3; ++repeat) {
    const auto t0 = std::chrono::steady_clock::now();
    links = analysis::link_frames(a, b, analysis::LinkParams{0.5 * d});
    link_seconds = std::min(link_seconds, seconds_since(t0));
  }
  std::vector<std::int64_t> ids(static_cast<std::size_t>(particles));
  for (long i = 0; i < particles; ++i) ids[std::size_t(i)] = i;
  const analysis::LinkScore link_score = analysis::score_links(links, ids, ids);
  const double links_per_s = double(links.linked) / link_seconds;

  std::string peer_json = "{\"skipped\": true}";
  if (peer) {
    const auto dir =
        std::filesystem::temp_directory_path() / ("vmst_bench_analysis_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    if (!json) std::fprintf(stderr, "bench analysis: running scikit-image + scipy (one thread)...\n");
    peer_json = run_peer(v, truth, d, dir);
    std::filesystem::remove_all(dir);
  }

  const double mvox1 = double(v.size()) / one.seconds / 1e6, mvox2 = double(v.size()) / two.seconds / 1e6;
  if (json) {
    std::printf(
        "{\"machine\": \"shared; figures indicative\", \"volume\": {\"edge\": %ld, \"particles\": %zu, "
        "\"phi\": %.3f, \"cnr\": %.1f},\n"
        " \"vmst\": {\"segment\": {\"seconds_1_thread\": %.4f, \"mvoxels_per_s_1_thread\": %.3f, "
        "\"cpu_seconds_1_thread\": %.4f, \"mvoxels_per_cpu_s_1_thread\": %.3f, \"seconds_2_threads\": %.4f, "
        "\"mvoxels_per_s_2_threads\": %.3f, \"speedup_2_threads\": %.3f, \"extra_bytes_per_voxel\": %.2f, "
        "%s},\n"
        "          \"link\": {\"particles\": %ld, \"seconds\": %.4f, \"links_per_s\": %.0f, \"efficiency\": "
        "%.6f, \"purity\": %.6f}},\n"
        " \"scikit_image\": %s,\n"
        " \"trackpy\": {\"run\": false, \"reason\": \"not packaged in Debian\", \"reference_links_per_s\": "
        "[23000, 48000], "
        "\"source\": \"shared/reference/analysis.md section 4.4\"}}\n",
        edge, truth.size(), phi, cnr, one.seconds, mvox1, one.cpu_seconds, double(v.size()) / one.cpu_seconds / 1e6,
        two.seconds, mvox2, one.seconds / two.seconds,
        extra_bytes_per_voxel, detection_json(one.score).c_str(), particles, link_seconds, links_per_s,
        link_score.efficiency, link_score.purity, peer_json.c_str());
    return 0;
  }
  std::printf("vmst bench analysis (machine shared: figures indicative)\n");
  std::printf("volume %ld^3, %zu spheres of 14 voxels, phi %.2f, CNR %.1f\n", edge, truth.size(), phi, cnr);
  std::printf(
      "segment  vmst 1 thread  %8.3f s  %7.2f Mvoxel/s   recall %.4f precision %.4f rms %.3f/%.3f/%.3f vx\n",
      one.seconds, mvox1, one.score.recall, one.score.precision, one.score.rms[0] / kVoxel,
      one.score.rms[1] / kVoxel, one.score.rms[2] / kVoxel);
  std::printf("segment  vmst 1 thread  %8.3f s CPU %5.2f Mvoxel per CPU second\n", one.cpu_seconds,
              double(v.size()) / one.cpu_seconds / 1e6);
  std::printf(
      "segment  vmst 2 threads %8.3f s  %7.2f Mvoxel/s   speedup %.2f, peak memory beyond input %.2f "
      "B/voxel\n",
      two.seconds, mvox2, one.seconds / two.seconds, extra_bytes_per_voxel);
  std::printf("segment  scikit-image   %s\n", peer_json.c_str());
  std::printf(
      "link     vmst 1 thread  %8.3f s  %9.0f links/s  (%ld particles, efficiency %.4f, purity %.4f)\n",
      link_seconds, links_per_s, particles, link_score.efficiency, link_score.purity);
  std::printf(
      "link     trackpy        not run (not packaged in Debian); reference 23-48 k links/s on this "
      "machine\n");
  return 0;
}

}  // namespace vmst::cli
