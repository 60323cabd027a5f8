#include "rt/embree_scene.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include <glm/gtc/matrix_inverse.hpp>

#include "core/error.h"
#include "core/shapes.h"
#include "rt/analytic.h"

namespace rt {

namespace {

const char* errorName(RTCError code) {
    switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    }
    return "error";
}

void writeBounds(RTCBounds* b, const double lo[3], const double hi[3]) {
    b->lower_x = float(lo[0]);
    b->lower_y = float(lo[1]);
    b->lower_z = float(lo[2]);
    b->upper_x = float(hi[0]);
    b->upper_y = float(hi[1]);
    b->upper_z = float(hi[2]);
}

void analyticBounds(const RTCBoundsFunctionArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    const glm::dmat4& worldFromObject = g.worldFromObject;
    double lo[3], hi[3];
    if (g.kind == GeometryKind::Sphere) {
        glm::dvec3 c = glm::dvec3(worldFromObject * glm::dvec4(g.center, 1.0));
        for (int i = 0; i < 3; ++i) {
            // Half extent of the ellipsoid along world axis i: r * |row i of the linear part|.
            double e = g.radius * std::sqrt(worldFromObject[0][i] * worldFromObject[0][i] +
                                            worldFromObject[1][i] * worldFromObject[1][i] +
                                            worldFromObject[2][i] * worldFromObject[2][i]);
            e = e * (1.0 + 1e-6) + 1e-7; // cover the float rounding of the box
            lo[i] = c[i] - e;
            hi[i] = c[i] + e;
        }
    } else {
        // The object-space box through the transform: the box of its eight corners.
        glm::dvec3 half = g.kind == GeometryKind::Torus
                              ? glm::dvec3(g.majorRadius + g.minorRadius, g.minorRadius, g.majorRadius + g.minorRadius)
                              : glm::dvec3(g.radius, g.halfHeight, g.radius);
        for (int i = 0; i < 3; ++i) {
            lo[i] = std::numeric_limits<double>::infinity();
            hi[i] = -lo[i];
        }
        for (int k = 0; k < 8; ++k) {
            glm::dvec3 corner((k & 1) ? half.x : -half.x, (k & 2) ? half.y : -half.y, (k & 4) ? half.z : -half.z);
            glm::dvec3 w = glm::dvec3(worldFromObject * glm::dvec4(corner, 1.0));
            for (int i = 0; i < 3; ++i) {
                lo[i] = std::min(lo[i], w[i]);
                hi[i] = std::max(hi[i], w[i]);
            }
        }
        for (int i = 0; i < 3; ++i) {
            double e = (hi[i] - lo[i]) * 1e-6 + 1e-7 * (1 + std::abs(lo[i]) + std::abs(hi[i]));
            lo[i] -= e;
            hi[i] += e;
        }
    }
    writeBounds(args->bounds_o, lo, hi);
}

// The world ray org + t dir in the shape's object space (the same t): analyticRoot's and the torus
// packet's one transform.
void toObject(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, glm::dvec3& o,
              glm::dvec3& d) {
    o = glm::dvec3(g.objectFromWorld * glm::dvec4(orgWorld, 1.0));
    d = glm::dvec3(g.objectFromWorld * glm::dvec4(dirWorld, 0.0));
}

// Ray i of an N-ray packet against the analytic shape, within the ray's [tnear, tfar].
bool intersectLane(const GeometryInfo& g, RTCRayN* ray, unsigned n, unsigned i, double& t, int& part) {
    glm::dvec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
    glm::dvec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
    return analyticRoot(g, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t, part);
}

// The lanes i0 .. i0 + 15 (those below n that `valid` marks) of an N-ray packet against the
// analytic shape: found[k] = true, t[k] and part[k] for lane i0 + k where it is hit. A torus takes
// its 16 lanes at once (rt::intersectTorus16, which gives what analyticRoot gives, bit for bit).
void chunkRoots(const GeometryInfo& g, RTCRayN* ray, unsigned n, const int* valid, unsigned i0, bool* found,
                double* t, int* part) {
    const unsigned count = std::min(16u, n - i0);
    if (g.kind != GeometryKind::Torus) {
        for (unsigned k = 0; k < count; ++k)
            found[k] = valid[i0 + k] == -1 && intersectLane(g, ray, n, i0 + k, t[k], part[k]);
        return;
    }
    TorusRays16 rays{};
    for (unsigned k = 0; k < count; ++k) {
        const unsigned i = i0 + k;
        if (valid[i] != -1) continue;
        glm::dvec3 oo, dd;
        toObject(g, {RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i)},
                 {RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i)}, oo, dd);
        rays.ox[k] = oo.x, rays.oy[k] = oo.y, rays.oz[k] = oo.z;
        rays.dx[k] = dd.x, rays.dy[k] = dd.y, rays.dz[k] = dd.z;
        rays.tNear[k] = RTCRayN_tnear(ray, n, i);
        rays.tFar[k] = RTCRayN_tfar(ray, n, i);
        rays.active[k] = 1;
    }
    alignas(64) int32_t hit[16];
    alignas(64) double tHit[16];
    intersectTorus16(g.majorRadius, g.minorRadius, rays, hit, tHit);
    for (unsigned k = 0; k < count; ++k) {
        found[k] = hit[k] != 0;
        t[k] = tHit[k];
        part[k] = 0;
    }
}

// Packet-capable (any N) intersection callback, so analytic shapes work with rtcIntersect16. It
// stores the double root (storeRoot) and leaves Ng zero: nothing reads an analytic hit's Ng, and
// shading takes the double normal at the stored root.
void analyticIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
    const unsigned n = args->N;
    for (unsigned i0 = 0; i0 < n; i0 += 16) {
        bool found[16];
        double t[16];
        int part[16];
        chunkRoots(g, ray, n, args->valid, i0, found, t, part);
        for (unsigned k = 0; k < std::min(16u, n - i0); ++k) {
            if (!found[k]) continue;
            const unsigned i = i0 + k;
            const StoredRoot stored = storeRoot(t[k], part[k]);
            RTCRayN_tfar(ray, n, i) = stored.t;
            RTCHitN_Ng_x(hit, n, i) = 0.0f;
            RTCHitN_Ng_y(hit, n, i) = 0.0f;
            RTCHitN_Ng_z(hit, n, i) = 0.0f;
            RTCHitN_u(hit, n, i) = stored.u;
            RTCHitN_v(hit, n, i) = stored.v;
            RTCHitN_primID(hit, n, i) = args->primID;
            RTCHitN_geomID(hit, n, i) = args->geomID;
            RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
        }
    }
}

void analyticOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    RTCRayN* ray = args->ray;
    const unsigned n = args->N;
    for (unsigned i0 = 0; i0 < n; i0 += 16) {
        bool found[16];
        double t[16];
        int part[16];
        chunkRoots(g, ray, n, args->valid, i0, found, t, part);
        for (unsigned k = 0; k < std::min(16u, n - i0); ++k)
            if (found[k]) RTCRayN_tfar(ray, n, i0 + k) = -std::numeric_limits<float>::infinity(); // "occluded"
    }
}

} // namespace

bool intersectSphere(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double tNear,
                     double tFar, double& tHit) {
    glm::dvec3 o = glm::dvec3(g.objectFromWorld * glm::dvec4(orgWorld, 1.0)) - g.center;
    glm::dvec3 d = glm::dvec3(g.objectFromWorld * glm::dvec4(dirWorld, 0.0));
    double a = glm::dot(d, d);
    double b = glm::dot(o, d);
    double c = glm::dot(o, o) - g.radius * g.radius;
    double disc = b * b - a * c;
    if (!(disc >= 0.0) || a == 0.0) return false;
    // The numerically stable pair of roots (no cancellation between -b and sqrt(disc)).
    double q = -(b + std::copysign(std::sqrt(disc), b));
    double t0 = q / a;
    double t1 = q != 0.0 ? c / q : t0;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 >= tNear && t0 <= tFar) {
        tHit = t0;
        return true;
    }
    if (t1 >= tNear && t1 <= tFar) { // the near root is cut off: the inside shows, as GL clips
        tHit = t1;
        return true;
    }
    return false;
}

const char* toString(GeometryKind kind) {
    switch (kind) {
    case GeometryKind::Mesh: return "mesh";
    case GeometryKind::Sphere: return "analytic sphere";
    case GeometryKind::Torus: return "analytic torus";
    case GeometryKind::Cylinder: return "analytic cylinder";
    }
    return "?";
}

GeometryKind referenceGeometry(const core::Object& object) {
    if (object.sphere) return GeometryKind::Sphere;
    if (object.torus) return GeometryKind::Torus;
    if (object.cylinder) return GeometryKind::Cylinder;
    return GeometryKind::Mesh;
}

bool analyticRoot(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double tNear,
                  double tFar, double& t, int& part) {
    part = 0;
    if (g.kind == GeometryKind::Sphere) {
        if (!intersectSphere(g, orgWorld, dirWorld, tNear, tFar, t)) return false;
    } else {
        glm::dvec3 o, d;
        toObject(g, orgWorld, dirWorld, o, d);
        if (g.kind == GeometryKind::Torus) {
            if (!intersectTorus(g.majorRadius, g.minorRadius, o, d, tNear, tFar, t)) return false;
        } else if (g.kind == GeometryKind::Cylinder) {
            CylinderPart p;
            if (!intersectCylinder(g.radius, g.halfHeight, g.caps, o, d, tNear, tFar, t, p)) return false;
            part = int(p);
        } else {
            return false;
        }
    }
    return true;
}

AnalyticHit analyticHitAt(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double t,
                          int part) {
    AnalyticHit hit;
    hit.t = t;
    hit.part = part;
    hit.pObject = glm::dvec3(g.objectFromWorld * glm::dvec4(orgWorld + t * dirWorld, 1.0));
    if (g.kind == GeometryKind::Sphere) {
        hit.pObject -= g.center;
        hit.nObject = hit.pObject; // radius times the unit normal: worldNormal normalizes
    } else if (g.kind == GeometryKind::Torus) {
        hit.nObject = torusNormal(g.majorRadius, hit.pObject);
    } else {
        hit.nObject = cylinderNormal(CylinderPart(part), hit.pObject);
    }
    return hit;
}

StoredRoot storeRoot(double t, int part) {
    const float tf = float(t);
    return {tf, float(t - double(tf)), float(part)};
}

glm::vec2 analyticUv(const GeometryInfo& g, const glm::dvec3& p, int part) {
    switch (g.kind) {
    case GeometryKind::Sphere: return core::sphereUv(glm::normalize(glm::vec3(p / g.radius)));
    case GeometryKind::Torus: return core::torusUv(p, g.majorRadius);
    case GeometryKind::Cylinder:
        if (part == int(CylinderPart::Side)) return core::cylinderSideUv(p, g.halfHeight);
        return core::cylinderCapUv(p, g.radius, part == int(CylinderPart::Top) ? 1 : -1);
    case GeometryKind::Mesh: break;
    }
    return glm::vec2(0);
}

glm::dvec3 worldNormal(const GeometryInfo& g, const glm::dvec3& nObject) {
    return glm::normalize(g.normalFromObject * nObject);
}

void embreeErrorCallback(void* user, RTCError code, const char* message) {
    // Never throw through Embree's C interface: record, and checkErrors() throws afterwards.
    auto* self = static_cast<EmbreeScene*>(user);
    if (self->firstError_.empty())
        self->firstError_ = std::string("Embree: ") + errorName(code) + (message ? std::string(": ") + message : "");
}

EmbreeScene::EmbreeScene(const core::Scene& scene, bool analytic, int threads, const std::string& maxIsa) {
    std::string config = threads > 0 ? "threads=" + std::to_string(threads) : std::string();
    if (!maxIsa.empty()) config += (config.empty() ? "max_isa=" : ",max_isa=") + maxIsa;
    device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!device_)
        core::failEnvironment(std::string("Embree: could not create a device: ") +
                              errorName(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(device_, embreeErrorCallback, this);
    scene_ = rtcNewScene(device_);
    // Watertight traversal: without it a ray through an edge or vertex that triangles share can
    // miss all of them (holes along a quad's diagonal, or a glimpse of a mesh's far side).
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    checkErrors();

    // geometries_ is reserved first so that the user-data pointers handed to Embree stay valid.
    size_t count = 0;
    for (const core::Object& obj : scene.objects)
        if ((analytic && referenceGeometry(obj) != GeometryKind::Mesh) || obj.mesh.triangleCount() > 0) ++count;
    geometries_.reserve(count);

    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const core::Object& obj = scene.objects[i];
        GeometryInfo info;
        info.object = int(i);
        RTCGeometry geom = nullptr;
        const GeometryKind kind = analytic ? referenceGeometry(obj) : GeometryKind::Mesh;
        if (kind != GeometryKind::Mesh) {
            info.kind = kind;
            glm::mat4 transform(1);
            if (kind == GeometryKind::Sphere) {
                const core::AnalyticSphere& s = *obj.sphere;
                transform = s.worldFromObject;
                info.center = glm::dvec3(s.center);
                info.radius = double(s.radius);
            } else if (kind == GeometryKind::Torus) {
                const core::AnalyticTorus& t = *obj.torus;
                transform = t.worldFromObject;
                info.majorRadius = double(t.majorRadius);
                info.minorRadius = double(t.minorRadius);
            } else {
                const core::AnalyticCylinder& c = *obj.cylinder;
                transform = c.worldFromObject;
                info.radius = double(c.radius);
                info.halfHeight = double(c.height) / 2.0;
                info.caps = c.caps;
            }
            info.worldFromObject = glm::dmat4(transform);
            info.objectFromWorld = glm::inverse(info.worldFromObject);
            info.normalFromObject = glm::inverseTranspose(glm::dmat3(info.worldFromObject));
            geometries_.push_back(info);
            geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
            rtcSetGeometryUserPrimitiveCount(geom, 1);
            rtcSetGeometryUserData(geom, &geometries_.back());
            rtcSetGeometryBoundsFunction(geom, analyticBounds, nullptr);
            rtcSetGeometryIntersectFunction(geom, analyticIntersect);
            rtcSetGeometryOccludedFunction(geom, analyticOccluded);
        } else if (obj.mesh.triangleCount() > 0) {
            const core::Mesh& m = obj.mesh;
            // Read once here, so that a packet on one mesh need not read each lane's material.
            // (materialIndex: without per-triangle materials, every triangle has the object's.)
            info.oneMaterial =
                m.materials.empty() ||
                (m.materials.size() == m.triangles.size() &&
                 std::adjacent_find(m.materials.begin(), m.materials.end(), std::not_equal_to<>()) == m.materials.end());
            geometries_.push_back(info);
            geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
            // Shared, not copied: core::Positions keeps the padding Embree's 16-byte loads need.
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m.positions.data(), 0,
                                       sizeof(glm::vec3), m.positions.size());
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.triangles.data(), 0,
                                       sizeof(glm::uvec3), m.triangles.size());
        } else {
            continue; // nothing to trace (an empty mesh)
        }
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(scene_, geom, unsigned(geometries_.size() - 1));
        rtcReleaseGeometry(geom); // the scene holds the reference now
        checkErrors();
    }
    rtcCommitScene(scene_); // builds the BVH
    checkErrors();
}

EmbreeScene::~EmbreeScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
}

void EmbreeScene::checkErrors() const {
    if (!firstError_.empty()) core::failEnvironment(firstError_);
    RTCError code = rtcGetDeviceError(device_);
    if (code != RTC_ERROR_NONE) core::failEnvironment(std::string("Embree: ") + errorName(code));
}

} // namespace rt
