#pragma once
// The Embree side of the ray caster: one device, one scene, one geometry per core::Object (so a
// hit's geomID names the object), triangle buffers shared with core's world-space meshes, and
// analytic spheres, tori and cylinders as user geometry for the `exact` mode. Traversal is
// watertight (RTC_SCENE_FLAG_ROBUST): a ray through a shared edge or vertex hits a triangle.
#include <cstdint>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include "core/scene.h"

namespace rt {

// What a geometry is: a triangle mesh, or one of the analytic shapes of the `exact` mode.
enum class GeometryKind { Mesh, Sphere, Torus, Cylinder };
const char* toString(GeometryKind kind); // "mesh", "analytic sphere", "analytic torus", "analytic cylinder"

// What the renderer needs to know about one Embree geometry.
struct GeometryInfo {
    int object = -1;                 // index into Scene::objects
    GeometryKind kind = GeometryKind::Mesh; // an analytic kind: user geometry, else the object's mesh
    glm::dmat4 worldFromObject{1};   // analytic shapes: the object's transform
    glm::dmat4 objectFromWorld{1};   // analytic shapes: its inverse
    glm::dmat3 normalFromObject{1};  // analytic shapes: inverse transpose of worldFromObject
    glm::dvec3 center{0};            // sphere: object space
    double radius = 1;               // sphere, cylinder: object space
    double majorRadius = 1, minorRadius = 0.25; // torus: object space
    double halfHeight = 1;           // cylinder: object space
    bool caps = true;                // cylinder
    bool oneMaterial = true;         // meshes: every triangle has the material of triangle 0
    bool analytic() const { return kind != GeometryKind::Mesh; }
};

// The geometry `exact` traces for `object`: its analytic shape when it has one, else its mesh.
GeometryKind referenceGeometry(const core::Object& object);

// A hit on an analytic shape: t along the world ray, and the surface point in object space.
struct AnalyticHit {
    double t = 0;
    glm::dvec3 pObject{0};           // object space (sphere: relative to its centre)
    glm::dvec3 nObject{0};           // outward normal, object space (unit; sphere: radius long)
    int part = 0;                    // cylinder: rt::CylinderPart (side, top, bottom); else 0
};
// Exact intersection of the world ray org + t dir with the analytic shape of `g`: the nearest root
// t in [tNear, tFar] (spheres fall back to the far root when the near one is cut off, as GL clips)
// and the part it lies on (a cylinder's rt::CylinderPart, else 0).
bool analyticRoot(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double tNear,
                  double tFar, double& t, int& part);
// The hit at a root t (and part) of the world ray org + t dir: its object-space point and normal.
AnalyticHit analyticHitAt(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double t,
                          int part);
// Embree keeps a hit's distance as a float. The intersection callback writes the float nearest the
// double root as tfar, and what it leaves out (the root minus that float) in the hit's u, with the
// part in v (analytic shapes have no barycentrics). storedRoot adds them back: the double root to
// ~1e-14 relative, so shading never solves the shape a second time.
struct StoredRoot {
    float t, u, v;
};
StoredRoot storeRoot(double t, int part);
inline double storedRoot(float t, float u) { return double(t) + double(u); }
inline int storedPart(float v) { return int(v); }
// The texture coordinates of the shape's (s, t) parameterization at (or nearest to) an object-space
// point of the given part (core::sphereUv, torusUv, cylinderSideUv/CapUv).
glm::vec2 analyticUv(const GeometryInfo& g, const glm::dvec3& pObject, int part);
// The world-space outward unit normal of an object-space normal.
glm::dvec3 worldNormal(const GeometryInfo& g, const glm::dvec3& nObject);

class EmbreeScene {
  public:
    // Builds the BVH over `scene` (which must outlive this object: its vertex and index arrays are
    // shared, not copied). analytic: spheres, tori and cylinders become exact user geometry (the
    // `exact` mode); otherwise every object traces its tessellation. threads: 0 = all hardware
    // threads. maxIsa: empty, or the widest instruction set Embree may use (its device setting
    // max_isa: sse2, sse4.2, avx, avx2, avx512). Throws core::Error (exit 3) with Embree's message
    // when Embree fails.
    EmbreeScene(const core::Scene& scene, bool analytic, int threads = 0, const std::string& maxIsa = {});
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    RTCScene handle() const { return scene_; }
    // Geometry id (as in RTCHit::geomID) -> what it is; RTC_INVALID_GEOMETRY_ID is not a key.
    const GeometryInfo& geometry(unsigned geomID) const { return geometries_[geomID]; }
    size_t geometryCount() const { return geometries_.size(); }
    // Throws core::Error (exit 3) if Embree reported an error since the last call.
    void checkErrors() const;

  private:
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::vector<GeometryInfo> geometries_;
    std::string firstError_;                      // set by Embree's error callback
    friend void embreeErrorCallback(void* user, RTCError code, const char* message);
};

// Exact ray-ellipsoid intersection in double: the nearest t in [tNear, tFar] where the world-space
// ray org + t dir meets the analytic sphere of `g` (falls back to the far root when the near one is
// cut off). Returns false on a miss.
bool intersectSphere(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double tNear,
                     double tFar, double& tHit);

// Embree's device error callback: records the first message for checkErrors().
void embreeErrorCallback(void* user, RTCError code, const char* message);

} // namespace rt
