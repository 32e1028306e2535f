// The peer for phong's rays per second: Intel Embree 3 tracing the very rays that
// `raybench --export DIR` wrote (see README.md for the files), on the same triangles, on
// the same number of threads, single rays and 4 × 4 packets.
//
//   caster DIR [--threads N] [--repeat K] [--config S]
//
// `--config` is Embree's device configuration string (`rtcNewDevice`), for instance
// `isa=avx2` to trace with Embree's AVX2 kernels where the CPU has AVX-512 as well.
//
// Each kind of ray is traced K times and the best time is printed, as raybench prints its
// own. A plane of the scene becomes a square of two triangles, 2000 units a side, around
// its point: Embree has no infinite planes.

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

namespace {

template <typename T>
std::vector<T> read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) {
        std::fprintf(stderr, "error: cannot read %s\n", path.c_str());
        std::exit(1);
    }
    const std::streamsize bytes = in.tellg();
    std::vector<T> values(static_cast<size_t>(bytes) / sizeof(T));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(values.data()), bytes);
    return values;
}

struct Vec3 {
    float x, y, z;
};

Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

Vec3 normalized(Vec3 v) {
    const float length = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return {v.x / length, v.y / length, v.z / length};
}

// Runs `work(i)` for i in [0, count) on `threads` threads, items handed out one at a time.
void in_parallel(size_t count, int threads, const std::function<void(size_t)>& work) {
    std::atomic<size_t> next{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
        pool.emplace_back([&] {
            for (size_t i = next++; i < count; i = next++) work(i);
        });
    }
    for (auto& thread : pool) thread.join();
}

// Lane `k` of `packet`: the ray with origin `r[0..3]` and direction `r[3..6]`, from 0 to `tfar`.
void set_lane(RTCRay16& packet, int k, const float* r, float tfar) {
    packet.org_x[k] = r[0];
    packet.org_y[k] = r[1];
    packet.org_z[k] = r[2];
    packet.dir_x[k] = r[3];
    packet.dir_y[k] = r[4];
    packet.dir_z[k] = r[5];
    packet.tnear[k] = 0.0f;
    packet.tfar[k] = tfar;
    packet.time[k] = 0.0f;
    packet.mask[k] = 0xFFFFFFFFu;
    packet.id[k] = k;
    packet.flags[k] = 0;
}

double best_of(int repeat, const std::function<void()>& run) {
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < repeat; ++r) {
        const auto start = std::chrono::steady_clock::now();
        run();
        const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
        best = std::min(best, took.count());
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: caster DIR [--threads N] [--repeat K] [--config S]\n");
        return 2;
    }
    const std::string dir = argv[1];
    int threads = 2;
    int repeat = 5;
    const char* config = nullptr;
    for (int i = 2; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--threads") == 0) threads = std::atoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--config") == 0) config = argv[i + 1];
    }

    std::vector<float> corners = read_all<float>(dir + "/triangles.f32");
    const std::vector<float> planes = read_all<float>(dir + "/planes.f32");
    const std::vector<float> primary = read_all<float>(dir + "/primary.f32");
    const std::vector<float> shadow = read_all<float>(dir + "/shadow.f32");
    const std::vector<uint32_t> bundle_sizes = read_all<uint32_t>(dir + "/shadow_bundles.u32");
    const size_t mesh_triangles = corners.size() / 9;
    for (size_t p = 0; p + 6 <= planes.size(); p += 6) {
        const Vec3 point{planes[p], planes[p + 1], planes[p + 2]};
        const Vec3 normal{planes[p + 3], planes[p + 4], planes[p + 5]};
        const Vec3 other = std::fabs(normal.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
        const Vec3 u = normalized(cross(normal, other));
        const Vec3 v = cross(normal, u);
        const float s = 1000.0f;
        auto at = [&](float a, float b) {
            return Vec3{point.x + s * (a * u.x + b * v.x), point.y + s * (a * u.y + b * v.y),
                        point.z + s * (a * u.z + b * v.z)};
        };
        const Vec3 quad[6] = {at(-1, -1), at(1, -1), at(1, 1), at(-1, -1), at(1, 1), at(-1, 1)};
        for (const Vec3& c : quad) corners.insert(corners.end(), {c.x, c.y, c.z});
    }
    const size_t triangles = corners.size() / 9;

    RTCDevice device = rtcNewDevice(config);
    const auto build_start = std::chrono::steady_clock::now();
    RTCScene scene = rtcNewScene(device);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * triangles));
    std::memcpy(vertices, corners.data(), corners.size() * sizeof(float));
    uint32_t* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles));
    for (uint32_t i = 0; i < 3 * triangles; ++i) indices[i] = i;
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    const std::chrono::duration<double> build = std::chrono::steady_clock::now() - build_start;

    const size_t primary_rays = primary.size() / 6;
    const size_t tiles = primary_rays / 64;
    if (primary_rays != 64 * tiles) {
        // Packets are a tile's quarters: a partial tile at the image's edge has none.
        std::fprintf(stderr, "error: the image must be whole 8 x 8 tiles (width and height multiples of 8)\n");
        return 1;
    }
    std::vector<unsigned char> hit(primary_rays);
    auto primary_single = [&] {
        in_parallel(tiles, threads, [&](size_t tile) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            for (size_t i = 64 * tile; i < 64 * tile + 64; ++i) {
                const float* r = &primary[6 * i];
                RTCRayHit rayhit{};
                rayhit.ray = {r[0], r[1], r[2], 0.0f, r[3], r[4], r[5], 0.0f,
                              std::numeric_limits<float>::infinity(), 0xFFFFFFFFu, 0, 0};
                rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(scene, &context, &rayhit);
                hit[i] = rayhit.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        });
    };
    // A tile's 64 rays are 8 rows of 8: its packets are its four 4 × 4 quarters.
    std::vector<unsigned char> hit_in_packets(primary_rays);
    auto primary_packets = [&] {
        in_parallel(tiles, threads, [&](size_t tile) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            for (int quarter = 0; quarter < 4; ++quarter) {
                alignas(64) RTCRayHit16 packet;
                alignas(64) int valid[16];
                size_t which[16];
                for (int k = 0; k < 16; ++k) {
                    const int row = 4 * (quarter / 2) + k / 4;
                    const int column = 4 * (quarter % 2) + k % 4;
                    const size_t i = 64 * tile + 8 * row + column;
                    const float* r = &primary[6 * i];
                    which[k] = i;
                    valid[k] = -1;
                    set_lane(packet.ray, k, r, std::numeric_limits<float>::infinity());
                    packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, scene, &context, &packet);
                for (int k = 0; k < 16; ++k) {
                    hit_in_packets[which[k]] = packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                }
            }
        });
    };

    const size_t shadow_rays = shadow.size() / 7;
    std::vector<size_t> bundle_start(bundle_sizes.size() + 1, 0);
    for (size_t b = 0; b < bundle_sizes.size(); ++b) {
        bundle_start[b + 1] = bundle_start[b] + bundle_sizes[b];
    }
    std::atomic<size_t> blocked{0};
    auto shadow_single = [&] {
        blocked = 0;
        in_parallel(bundle_sizes.size(), threads, [&](size_t b) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            size_t mine = 0;
            for (size_t i = bundle_start[b]; i < bundle_start[b + 1]; ++i) {
                const float* r = &shadow[7 * i];
                RTCRay ray{r[0], r[1], r[2], 0.0f, r[3], r[4], r[5], 0.0f, r[6], 0xFFFFFFFFu, 0, 0};
                rtcOccluded1(scene, &context, &ray);
                mine += ray.tfar < 0.0f;
            }
            blocked += mine;
        });
    };
    std::atomic<size_t> blocked_in_packets{0};
    auto shadow_packets = [&] {
        blocked_in_packets = 0;
        in_parallel(bundle_sizes.size(), threads, [&](size_t b) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            size_t mine = 0;
            for (size_t first = bundle_start[b]; first < bundle_start[b + 1]; first += 16) {
                alignas(64) RTCRay16 packet;
                alignas(64) int valid[16];
                for (int k = 0; k < 16; ++k) {
                    const size_t i = first + k;
                    valid[k] = i < bundle_start[b + 1] ? -1 : 0;
                    const float* r = &shadow[7 * std::min(i, bundle_start[b + 1] - 1)];
                    set_lane(packet, k, r, r[6]);
                }
                rtcOccluded16(valid, scene, &context, &packet);
                for (int k = 0; k < 16; ++k) mine += valid[k] && packet.tfar[k] < 0.0f;
            }
            blocked_in_packets += mine;
        });
    };

    const double single = best_of(repeat, primary_single);
    const double packets = best_of(repeat, primary_packets);
    const double shadow_one = best_of(repeat, shadow_single);
    const double shadow_16 = best_of(repeat, shadow_packets);
    size_t hits = 0, hits_in_packets = 0;
    for (size_t i = 0; i < primary_rays; ++i) {
        hits += hit[i];
        hits_in_packets += hit_in_packets[i];
    }
    std::printf(
        "embree %d.%d.%d: %zu triangles (%zu of meshes), %d threads, build %.3f s, native "
        "packets of 4/8/16: %d/%d/%d\n",
        RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH, triangles, mesh_triangles,
        threads, build.count(),
        static_cast<int>(rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED)),
        static_cast<int>(rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED)),
        static_cast<int>(
            rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED)));
    std::printf("primary: %zu rays, %zu hits, single %.4f s, %.1f M rays/s\n", primary_rays, hits,
                single, primary_rays / single / 1e6);
    std::printf("primary, 4x4 packets: %zu hits, %.4f s, %.1f M rays/s\n", hits_in_packets,
                packets, primary_rays / packets / 1e6);
    std::printf("shadow: %zu rays, %zu blocked, single %.4f s, %.1f M rays/s\n", shadow_rays,
                blocked.load(), shadow_one, shadow_rays / shadow_one / 1e6);
    std::printf("shadow, packets of 16: %zu blocked, %.4f s, %.1f M rays/s\n",
                blocked_in_packets.load(), shadow_16, shadow_rays / shadow_16 / 1e6);
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    return 0;
}
