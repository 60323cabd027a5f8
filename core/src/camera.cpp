#include "core/camera.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace core {

glm::mat4 Camera::viewFromWorld() const { return glm::lookAt(eye, target, up); }

glm::mat4 Camera::clipFromView(float aspect) const {
    return glm::perspective(glm::radians(fovy), aspect, near, far);
}

glm::vec3 Camera::forward() const { return glm::normalize(target - eye); }

glm::vec2 ndcFromPixel(glm::vec2 pixel, int width, int height) {
    return {2.0f * pixel.x / float(width) - 1.0f, 1.0f - 2.0f * pixel.y / float(height)};
}

Ray cameraRay(const Camera& camera, int width, int height, glm::vec2 pixel) {
    // The view basis of glm::lookAt, in double: f forward, s right, u up (world space).
    glm::dvec3 eye(camera.eye);
    glm::dvec3 f = glm::normalize(glm::dvec3(camera.target) - eye);
    glm::dvec3 s = glm::normalize(glm::cross(f, glm::dvec3(camera.up)));
    glm::dvec3 u = glm::cross(s, f);
    double tanHalf = std::tan(glm::radians(double(camera.fovy)) * 0.5);
    double aspect = double(width) / double(height);
    double ndcX = 2.0 * double(pixel.x) / double(width) - 1.0;
    double ndcY = 1.0 - 2.0 * double(pixel.y) / double(height);
    // View-space direction (x, y, -1) scaled so that its depth along f is 1.
    glm::dvec3 d = f + s * (ndcX * tanHalf * aspect) + u * (ndcY * tanHalf);
    double len = glm::length(d);
    Ray ray;
    ray.origin = camera.eye;
    ray.dir = glm::vec3(d / len);
    // The view depth of origin + t dir is t / len (d has depth 1), so depth in [near, far]
    // is t in [near * len, far * len].
    ray.tNear = float(double(camera.near) * len);
    ray.tFar = float(double(camera.far) * len);
    return ray;
}

} // namespace core
