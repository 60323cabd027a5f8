#include "rt/embree_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/gtc/matrix_inverse.hpp>

#include "core/error.h"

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

void sphereBounds(const RTCBoundsFunctionArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    glm::dmat4 worldFromObject = glm::inverse(g.objectFromWorld);
    glm::dvec3 c = glm::dvec3(worldFromObject * glm::dvec4(g.center, 1.0));
    RTCBounds* b = args->bounds_o;
    float lo[3], hi[3];
    for (int i = 0; i < 3; ++i) {
        // Half extent of the ellipsoid along world axis i: r * |row i of the linear part|.
        double e = g.radius * std::sqrt(worldFromObject[0][i] * worldFromObject[0][i] +
                                        worldFromObject[1][i] * worldFromObject[1][i] +
                                        worldFromObject[2][i] * worldFromObject[2][i]);
        e = e * (1.0 + 1e-6) + 1e-7; // cover the float rounding of the box
        lo[i] = float(c[i] - e);
        hi[i] = float(c[i] + e);
    }
    b->lower_x = lo[0];
    b->lower_y = lo[1];
    b->lower_z = lo[2];
    b->upper_x = hi[0];
    b->upper_y = hi[1];
    b->upper_z = hi[2];
}

// Packet-capable (any N) intersection callback, so spheres work with rtcIntersect16.
void sphereIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
    const unsigned n = args->N;
    for (unsigned i = 0; i < n; ++i) {
        if (args->valid[i] != -1) continue;
        glm::dvec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
        glm::dvec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
        double t;
        if (!intersectSphere(g, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t)) continue;
        glm::dvec3 pObj = glm::dvec3(g.objectFromWorld * glm::dvec4(o + t * d, 1.0)) - g.center;
        glm::dvec3 ng = g.normalFromObject * pObj; // world space, outward, unnormalized
        RTCRayN_tfar(ray, n, i) = float(t);
        RTCHitN_Ng_x(hit, n, i) = float(ng.x);
        RTCHitN_Ng_y(hit, n, i) = float(ng.y);
        RTCHitN_Ng_z(hit, n, i) = float(ng.z);
        RTCHitN_u(hit, n, i) = 0.0f; // uv is recomputed analytically by the shader
        RTCHitN_v(hit, n, i) = 0.0f;
        RTCHitN_primID(hit, n, i) = args->primID;
        RTCHitN_geomID(hit, n, i) = args->geomID;
        RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
    }
}

void sphereOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto& g = *static_cast<const GeometryInfo*>(args->geometryUserPtr);
    RTCRayN* ray = args->ray;
    const unsigned n = args->N;
    for (unsigned i = 0; i < n; ++i) {
        if (args->valid[i] != -1) continue;
        glm::dvec3 o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i), RTCRayN_org_z(ray, n, i));
        glm::dvec3 d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i));
        double t;
        if (intersectSphere(g, o, d, RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), t))
            RTCRayN_tfar(ray, n, i) = -std::numeric_limits<float>::infinity(); // Embree's "occluded"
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

void embreeErrorCallback(void* user, RTCError code, const char* message) {
    // Never throw through Embree's C interface: record, and checkErrors() throws afterwards.
    auto* self = static_cast<EmbreeScene*>(user);
    if (self->firstError_.empty())
        self->firstError_ = std::string("Embree: ") + errorName(code) + (message ? std::string(": ") + message : "");
}

EmbreeScene::EmbreeScene(const core::Scene& scene, bool analyticSpheres, int threads) {
    std::string config = threads > 0 ? "threads=" + std::to_string(threads) : std::string();
    device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!device_)
        core::failEnvironment(std::string("Embree: could not create a device: ") +
                              errorName(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(device_, embreeErrorCallback, this);
    scene_ = rtcNewScene(device_);
    checkErrors();

    // geometries_ is reserved first so that the user-data pointers handed to Embree stay valid.
    size_t count = 0;
    for (const core::Object& obj : scene.objects)
        if ((analyticSpheres && obj.sphere) || obj.mesh.triangleCount() > 0) ++count;
    geometries_.reserve(count);
    size_t padCount = 0;
    for (const core::Object& obj : scene.objects)
        if (obj.mesh.positions.capacity() <= obj.mesh.positions.size()) ++padCount;
    padded_.reserve(padCount);

    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const core::Object& obj = scene.objects[i];
        GeometryInfo info;
        info.object = int(i);
        RTCGeometry geom = nullptr;
        if (analyticSpheres && obj.sphere) {
            const core::AnalyticSphere& s = *obj.sphere;
            info.analyticSphere = true;
            glm::dmat4 worldFromObject(s.worldFromObject);
            info.objectFromWorld = glm::inverse(worldFromObject);
            info.normalFromObject = glm::inverseTranspose(glm::dmat3(worldFromObject));
            info.center = glm::dvec3(s.center);
            info.radius = double(s.radius);
            geometries_.push_back(info);
            geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
            rtcSetGeometryUserPrimitiveCount(geom, 1);
            rtcSetGeometryUserData(geom, &geometries_.back());
            rtcSetGeometryBoundsFunction(geom, sphereBounds, nullptr);
            rtcSetGeometryIntersectFunction(geom, sphereIntersect);
            rtcSetGeometryOccludedFunction(geom, sphereOccluded);
        } else if (obj.mesh.triangleCount() > 0) {
            const core::Mesh& m = obj.mesh;
            geometries_.push_back(info);
            geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
            // Embree reads vertices with 16-byte loads, so 4 bytes past the last vertex must be
            // readable. A vector with spare capacity provides them; otherwise (and only then) the
            // positions are copied into a buffer with one extra vertex.
            const void* vertices = m.positions.data();
            if (m.positions.capacity() <= m.positions.size()) {
                padded_.emplace_back(m.positions.size() + 1, glm::vec3(0));
                std::copy(m.positions.begin(), m.positions.end(), padded_.back().begin());
                vertices = padded_.back().data();
            }
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices, 0,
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
