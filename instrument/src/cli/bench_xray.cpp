// `vmst bench xray`: the virtual CT against scikit-image on this machine. One run reconstructs
// the same parallel-beam sinogram with vmst's FBP and skimage's iradon (ramp filter, linear
// interpolation), compares both images, and measures vmst's back-projection rates (parallel
// beam and FDK, one and two threads), the forward projection of 100 000 spheres onto a
// 1024 x 1024 detector and the peak memory of a streamed 512^3 FDK from 800 projections
// (optionally also of the same scan held in memory).
// Rates are given by wall time and by CPU time: on a shared machine the CPU-time figure is the
// one that says what a core does.
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "subcommands.h"
#include "vmst/instrument/cli.h"
#include "vmst/core/h5.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/io.h"
#include "vmst/xray/project.h"
#include "vmst/xray/reconstruct.h"
#include "vmst/xray/workload.h"

namespace vmst::cli {
namespace {

using namespace vmst::xray;

struct Timing {
  double wall = 0, cpu = 0;  // seconds
};

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

template <typename F>
Timing best_of(int repeats, F&& run) {
  Timing best{1e300, 1e300};
  for (int r = 0; r < repeats; ++r) {
    const auto wall = std::chrono::steady_clock::now();
    const double cpu = process_cpu_seconds();
    run();
    best.wall = std::min(best.wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count());
    best.cpu = std::min(best.cpu, process_cpu_seconds() - cpu);
  }
  return best;
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

// 150 random discs of radius n/40 inside the inscribed circle, as spheres cut at z = 0.
Scene disc_phantom(int n, double pixel) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1, 1);
  const double r = n / 40.0 * pixel, limit = 0.5 * n * pixel - r - 2 * pixel;
  while (scene.spheres.size() < 150) {
    const double x = unit(rng) * limit, y = unit(rng) * limit;
    if (std::hypot(x, y) < limit) scene.spheres.push_back({x, y, 0, r, 0, 0});
  }
  return scene;
}

ScanParams parallel_scan(int n, int rows, int views, double pixel) {
  ScanParams p;
  p.beam = Beam::parallel;
  p.detector_columns = n;
  p.detector_rows = rows;
  p.binning = 1;
  p.detector_pixel_pitch = pixel;
  p.view_count = views;
  p.angle_range = M_PI;
  return p;
}

std::vector<float> line_integral_frames(const Scene& scene, const ScanGeometry& g, int supersampling) {
  Projector projector(scene, g, {.supersampling = supersampling});
  const std::size_t frame = std::size_t(g.rows) * g.columns;
  std::vector<float> p(frame * g.view_count()), paths(frame);
  const double mu = scene.materials[0].mu_effective;
  for (int k = 0; k < g.view_count(); ++k) {
    projector.path_lengths(k, paths);
    for (std::size_t q = 0; q < frame; ++q) p[k * frame + q] = float(mu * paths[q]);
  }
  return p;
}

// skimage's iradon on the sinogram file; returns its best time and writes its image.
struct PeerResult {
  bool ok = false;
  double seconds = 0;
  std::string version;
  std::vector<float> image;
};

PeerResult run_skimage(const std::vector<float>& sinogram, int n, int views, int repeats) {
  const auto dir = std::filesystem::temp_directory_path() / ("vmst_bench_xray_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto sino_path = dir / "sinogram.f32", image_path = dir / "image.f32", script_path = dir / "iradon.py";
  std::ofstream(sino_path, std::ios::binary).write(reinterpret_cast<const char*>(sinogram.data()),
                                                    std::streamsize(sinogram.size() * sizeof(float)));
  std::ofstream(script_path) << R"(import sys, time
import numpy as np, skimage
from skimage.transform import iradon
sino_path, image_path, n, m, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
# vmst writes [view][column]; skimage wants [column][view].
sinogram = np.fromfile(sino_path, dtype=np.float32).reshape(m, n).T.astype(np.float64)
theta = np.arange(m) * 180.0 / m
best = 1e300
for _ in range(repeats):
    t = time.perf_counter()
    image = iradon(sinogram, theta=theta, filter_name='ramp', interpolation='linear', circle=True)
    best = min(best, time.perf_counter() - t)
image.astype(np.float32).tofile(image_path)
print(best, skimage.__version__)
)";
  const std::string command = "OMP_NUM_THREADS=1 /usr/bin/python3 " + script_path.string() + " " + sino_path.string() +
                              " " + image_path.string() + " " + std::to_string(n) + " " + std::to_string(views) +
                              " " + std::to_string(repeats) + " 2>&1";
  PeerResult result;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char line[512] = {0};
    std::string output;
    while (std::fgets(line, sizeof line, pipe)) output += line;
    if (pclose(pipe) == 0) {
      char version[64] = {0};
      if (std::sscanf(output.c_str(), "%lf %63s", &result.seconds, version) == 2) {
        result.version = version;
        result.image.resize(std::size_t(n) * n);
        std::ifstream(image_path, std::ios::binary)
            .read(reinterpret_cast<char*>(result.image.data()), std::streamsize(result.image.size() * sizeof(float)));
        result.ok = true;
      }
    } else {
      std::fprintf(stderr, "bench xray: skimage failed:\n%s", output.c_str());
    }
  }
  std::filesystem::remove_all(dir);
  return result;
}

// vmst's [y][x] image against skimage's [row][column], inside the inscribed circle, in 1/m.
// skimage projects with s = x cos(theta) - y sin(theta), x = column - n//2, y = row - n//2:
// vmst's convention (s = x cos - y sin, u = +x at angle 0) with the axis and the image centre
// on pixel n//2 instead of (n-1)/2, which the vmst reconstruction is given (see below).
struct Comparison {
  double rms = 0, reference_rms = 0;
};

Comparison compare(const std::vector<float>& ours, const std::vector<float>& theirs, int n) {
  double sum = 0, reference = 0;
  int count = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (std::hypot(x - n / 2, y - n / 2) > 0.5 * n - 2) continue;
      const double a = ours[std::size_t(y) * n + x], b = theirs[std::size_t(y) * n + x];
      sum += (a - b) * (a - b);
      reference += a * a;
      ++count;
    }
  return {std::sqrt(sum / count), std::sqrt(reference / count)};
}

// Back-projection rate of the shared workload (a slab near the volume top, random rows).
Timing time_backprojection(Beam beam, int n, int views, int slices, int threads) {
  omp_set_num_threads(threads);
  const BackprojectionWorkload workload = backprojection_workload(beam, n, views, slices);
  std::vector<float> slab(workload.slab_size());
  return best_of(3, [&] { workload.run(slab); });
}

// Peak memory of a 512^3 FDK from 800 projections, streamed: the scan is written frame by frame
// to an NXtomo file, each slab reads only its rows from it, and the volume is written slab by
// slab. With `in_memory` the same scan is then also taken the old way (all frames held,
// corrected, the whole volume returned); ru_maxrss only grows, so the second figure is that run.
struct MemoryRun {
  double streamed_rss = 0, streamed_seconds = 0, in_memory_rss = 0, in_memory_seconds = 0;
  double inner_sum = 0;
  long inner_count = 0;
};

MemoryRun memory_run(int n, int views, bool in_memory) {
  CtParams ct;
  ct.scan.detector_columns = ct.scan.detector_rows = 2 * n;
  ct.scan.view_count = views;
  ct.project.supersampling = 1;
  ct.detector.photons = 5e4;  // 50 100 ADU open beam at gain 1: within uint16
  ct.detector.readout.gain = 1;
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  scene.spheres.push_back({0, 0, 0, 0.3 * n * ct.scan.object_pixel_size(), 0, 0});
  ReconParams recon;
  recon.volume = {n, n, n, ct.scan.object_pixel_size(), Vec3::Zero()};
  const ScanGeometry g = make_geometry(ct.scan);
  const auto file_name =
      (std::filesystem::temp_directory_path() / ("vmst_bench_xray_scan_" + std::to_string(::getpid()) + ".h5")).string();
  MemoryRun run;
  auto start = std::chrono::steady_clock::now();
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    acquire_nxtomo(scene, ct, file, "entry");
    const NxtomoReader reader(file.group("entry"));
    const VolumeWriter writer(file, "volume", recon.volume);
    reconstruct(
        g, recon,
        [&](int view, int row_begin, int row_end, std::span<float> out) {
          reader.line_integrals(view, row_begin, row_end, out);
        },
        [&](int z_begin, int z_end, std::span<const float> slab) {
          writer.write_slab(z_begin, z_end, slab);
          // Mean over the inner half of the sphere's radius (noise averages out there).
          for (int z = z_begin; z < z_end; ++z)
            for (int y = 0; y < n; ++y)
              for (int x = 0; x < n; ++x)
                if (std::hypot(x - 0.5 * (n - 1), y - 0.5 * (n - 1), z - 0.5 * (n - 1)) < 0.15 * n) {
                  run.inner_sum += slab[(std::size_t(z - z_begin) * n + y) * n + x];
                  ++run.inner_count;
                }
        });
  }
  std::filesystem::remove(file_name);
  run.streamed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.streamed_rss = peak_rss_mb();
  if (in_memory) {
    start = std::chrono::steady_clock::now();
    const Radiographs frames = acquire(scene, ct);
    const std::vector<float> volume = reconstruct_volume(g, recon, corrected_line_integrals(frames));
    run.in_memory_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    run.in_memory_rss = peak_rss_mb();
  }
  return run;
}

}  // namespace

int run_bench_xray(std::span<const std::string> args) {
  Options options("bench xray", "the virtual CT against scikit-image (FBP) and its own speed targets", args);
  const bool json = options.flag("json", "print one JSON object instead of a table");
  const int n = int(options.integer_or("size", 512, "image size N of the FBP comparison (N x N, N columns)"));
  const int views = int(options.integer_or("angles", 360, "projection angles over 180 deg for the comparison"));
  const int memory_n = int(options.integer_or("memory-size", 512, "volume edge of the peak-memory FDK (0: skip)"));
  const int memory_views = int(options.integer_or("memory-views", 800, "projections of the peak-memory FDK"));
  const bool memory_in_memory =
      options.flag("memory-in-memory", "also run the peak-memory scan the old way (all projections in memory)");
  const bool skip_peer = options.flag("no-peer", "do not run skimage");
  if (!options.finish()) return 0;
  if (n < 16 || views < 2 || memory_n < 0 || memory_views < 2) throw UsageError("bench xray: sizes too small");
  const int max_threads = omp_get_max_threads();

  // 1. Peak memory of a streamed 512^3 FDK first, while the process is still small.
  const double baseline_rss = peak_rss_mb();
  MemoryRun memory;
  if (memory_n > 0) {
    memory = memory_run(memory_n, memory_views, memory_in_memory);
    if (!json)
      std::fprintf(stderr, "memory run: %.1f /m inside the sphere (of 220 /m)\n",
                   memory.inner_sum / std::max(1L, memory.inner_count));
  }
  const double memory_unbounded_mb =
      (double(memory_views) * memory_n * memory_n + double(memory_n) * memory_n * memory_n) * 4 / 1048576.0;

  // 2. The FBP comparison on the same sinogram.
  const double pixel = 2.2e-6;
  const ScanGeometry g = make_geometry(parallel_scan(n, 1, views, pixel));
  const std::vector<float> sinogram = line_integral_frames(disc_phantom(n, pixel), g, 4);
  // skimage's centre convention (pixel n//2) for the reconstruction of the same sinogram.
  const double shift = (n / 2 - 0.5 * (n - 1)) * pixel;
  ScanParams skimage_scan = parallel_scan(n, 1, views, pixel);
  skimage_scan.axis_offset = shift;
  const ScanGeometry g_peer = make_geometry(skimage_scan);
  omp_set_num_threads(1);
  ReconParams recon;
  recon.volume = {n, n, 1, pixel, Vec3(-shift, -shift, 0)};
  std::vector<float> image;
  const Timing vmst_fbp = best_of(3, [&] { image = reconstruct_volume(g_peer, recon, sinogram); });
  PeerResult peer;
  if (!skip_peer) peer = run_skimage(sinogram, n, views, 2);
  Comparison comparison;
  if (peer.ok) {
    for (float& v : peer.image) v = float(v / pixel);  // skimage works in per-pixel units
    comparison = compare(image, peer.image, n);
  }
  const double fbp_updates = double(n) * n * views;

  // 3. Back-projection rates on slabs, one and two threads.
  const Timing bp1 = time_backprojection(Beam::parallel, 512, 360, 16, 1);
  const Timing bp2 = time_backprojection(Beam::parallel, 512, 360, 16, std::min(2, max_threads));
  const Timing fdk1 = time_backprojection(Beam::cone, 512, 360, 16, 1);
  const Timing fdk2 = time_backprojection(Beam::cone, 512, 360, 16, std::min(2, max_threads));
  const double bp_updates = 512.0 * 512 * 16 * 360;

  // 4. Forward projection: 100 000 beads (r = 15 um = 6.8 px) onto 1024 x 1024, one thread.
  omp_set_num_threads(1);
  Timing forward;
  {
    const ScanGeometry cone = make_geometry(instrument_scan(Beam::cone, 8));
    const Scene beads = bead_pack(100000);
    Projector projector(beads, cone, {.supersampling = 1});
    std::vector<float> paths(std::size_t(cone.rows) * cone.columns);
    int view = 0;
    forward = best_of(5, [&] { projector.path_lengths(view++, paths); });
  }
  omp_set_num_threads(max_threads);

  auto gups = [](double updates, double seconds) { return updates / seconds * 1e-9; };
  if (json) {
    std::printf(
        "{\"machine_note\": \"shared 2-core machine; cpu-time rates are per core\", \"size\": %d, \"angles\": %d,\n"
        " \"vmst\": {\"fbp_seconds\": %.4f, \"fbp_gups_wall\": %.3f, \"fbp_gups_cpu\": %.3f,\n"
        "   \"backproject_parallel_gups_cpu\": {\"1\": %.3f, \"2\": %.3f}, \"backproject_parallel_gups_wall\": {\"1\": %.3f, \"2\": %.3f},\n"
        "   \"fdk_gups_cpu\": {\"1\": %.3f, \"2\": %.3f}, \"fdk_gups_wall\": {\"1\": %.3f, \"2\": %.3f},\n"
        "   \"forward_ms_per_view_1024_100k_spheres\": {\"wall\": %.2f, \"cpu\": %.2f},\n"
        "   \"fdk_memory\": {\"size\": %d, \"views\": %d, \"streamed_peak_rss_mb\": %.1f, \"baseline_rss_mb\": %.1f, "
        "\"projections_plus_volume_mb\": %.1f, \"streamed_seconds\": %.1f, \"in_memory_peak_rss_mb\": %.1f, "
        "\"in_memory_seconds\": %.1f}},\n"
        " \"peer\": {\"name\": \"skimage.transform.iradon\", \"ran\": %s, \"version\": \"%s\", \"seconds\": %.4f, \"gups\": %.3f},\n"
        " \"rms_difference_per_m\": %.4f, \"rms_image_per_m\": %.4f, \"rms_relative\": %.3e}\n",
        n, views, vmst_fbp.wall, gups(fbp_updates, vmst_fbp.wall), gups(fbp_updates, vmst_fbp.cpu),
        gups(bp_updates, bp1.cpu), gups(bp_updates, bp2.cpu), gups(bp_updates, bp1.wall), gups(bp_updates, bp2.wall),
        gups(bp_updates, fdk1.cpu), gups(bp_updates, fdk2.cpu), gups(bp_updates, fdk1.wall),
        gups(bp_updates, fdk2.wall), 1e3 * forward.wall, 1e3 * forward.cpu, memory_n, memory_views, memory.streamed_rss,
        baseline_rss, memory_unbounded_mb, memory.streamed_seconds, memory.in_memory_rss, memory.in_memory_seconds, peer.ok ? "true" : "false", peer.version.c_str(),
        peer.seconds, peer.ok ? gups(fbp_updates, peer.seconds) : 0.0, comparison.rms, comparison.reference_rms,
        comparison.reference_rms > 0 ? comparison.rms / comparison.reference_rms : 0.0);
    return 0;
  }
  std::printf("vmst bench xray (shared machine: CPU-time rates are per core; wall times include waiting)\n\n");
  std::printf("FBP %d x %d from %d angles, ramp, linear interpolation, 1 thread\n", n, n, views);
  std::printf("  %-26s %9.3f s  %7.3f G updates/s (wall)  %7.3f (cpu)\n", "vmst", vmst_fbp.wall,
              gups(fbp_updates, vmst_fbp.wall), gups(fbp_updates, vmst_fbp.cpu));
  if (peer.ok)
    std::printf("  %-26s %9.3f s  %7.3f G updates/s\n  RMS difference %.4f /m (image RMS %.4f /m, relative %.2e)\n",
                ("skimage " + peer.version + " iradon").c_str(), peer.seconds, gups(fbp_updates, peer.seconds),
                comparison.rms, comparison.reference_rms, comparison.rms / comparison.reference_rms);
  else
    std::printf("  skimage: not run\n");
  std::printf("\nback-projection, 512 x 512 x 16 slab, 360 views    1 thread      2 threads\n");
  std::printf("  parallel beam [G updates/s per core, cpu]    %7.3f       %7.3f\n", gups(bp_updates, bp1.cpu),
              gups(bp_updates, bp2.cpu));
  std::printf("  parallel beam [G updates/s, wall]            %7.3f       %7.3f\n", gups(bp_updates, bp1.wall),
              gups(bp_updates, bp2.wall));
  std::printf("  FDK           [G updates/s per core, cpu]    %7.3f       %7.3f\n", gups(bp_updates, fdk1.cpu),
              gups(bp_updates, fdk2.cpu));
  std::printf("  FDK           [G updates/s, wall]            %7.3f       %7.3f\n", gups(bp_updates, fdk1.wall),
              gups(bp_updates, fdk2.wall));
  std::printf("\nforward projection, 100 000 spheres, 1024 x 1024, 1 thread: %.1f ms wall, %.1f ms cpu per view\n",
              1e3 * forward.wall, 1e3 * forward.cpu);
  if (memory_n > 0) {
    std::printf("FDK %d^3 from %d projections, streamed (scan to NXtomo, slabs from its rows, volume to HDF5): "
                "peak RSS %.0f MB (process start %.0f MB; projections + volume would be %.0f MB), %.0f s\n",
                memory_n, memory_views, memory.streamed_rss, baseline_rss, memory_unbounded_mb, memory.streamed_seconds);
    if (memory_in_memory)
      std::printf("  the same scan held in memory (acquire, corrected_line_integrals, reconstruct_volume): peak RSS "
                  "%.0f MB, %.0f s\n", memory.in_memory_rss, memory.in_memory_seconds);
  }
  return 0;
}

}  // namespace vmst::cli
