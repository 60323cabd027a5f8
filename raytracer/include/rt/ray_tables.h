#pragma once
// The ray caster's camera rays. PixelCamera: core::cameraRay with the view basis computed once (the
// same double operations in the same order, so the same rays bit for bit; the texture footprint's
// differential rays). RayTables: the primary rays of a render, core::cameraRay's direction split
// into a term per pixel column and one per pixel row, computed in double once per render and kept
// in float, so a ray's set-up is an add, a length and a division in float: within 1e-6 of
// core::cameraRay in every direction component and relatively in tNear and tFar
// (tests/rt_exact_test.cpp holds both claims).
#include <cmath>
#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "core/camera.h"

namespace rt {

struct PixelCamera {
    glm::vec3 eyeF{0};
    glm::dvec3 f{0}, s{0}, u{0};
    double tanHalf = 0, aspect = 1, near = 0, far = 0;
    int width = 1, height = 1;

    PixelCamera(const core::Camera& camera, int w, int h) : width(w), height(h) {
        glm::dvec3 eye(camera.eye);
        eyeF = camera.eye;
        f = glm::normalize(glm::dvec3(camera.target) - eye);
        s = glm::normalize(glm::cross(f, glm::dvec3(camera.up)));
        u = glm::cross(s, f);
        tanHalf = std::tan(glm::radians(double(camera.fovy)) * 0.5);
        aspect = double(w) / double(h);
        near = double(camera.near);
        far = double(camera.far);
    }
    // f + s * (ndcX ...) + u * (ndcY ...) of core::cameraRay, as the column and the row part.
    glm::dvec3 columnTerm(float px) const { // continuous pixel position x
        double ndcX = 2.0 * double(px) / double(width) - 1.0;
        return f + s * (ndcX * tanHalf * aspect);
    }
    glm::dvec3 rowTerm(float py) const { // continuous pixel position y, downwards
        double ndcY = 1.0 - 2.0 * double(py) / double(height);
        return u * (ndcY * tanHalf);
    }
    core::Ray ray(float px, float py) const {
        glm::dvec3 d = columnTerm(px) + rowTerm(py);
        double len = glm::length(d);
        core::Ray r;
        r.origin = eyeF;
        r.dir = glm::vec3(d / len);
        r.tNear = float(near * len);
        r.tFar = float(far * len);
        return r;
    }
};

// Column and row terms at each sub-pixel offset of `strata` x `strata` strata, and at the pixel
// centre (offset index `strata`, the centre packet of an even grid), one array per component (a
// packet's set-up loads four consecutive terms of one component as one vector). Tables run 3
// entries past the image, so a 4-wide pixel block at the edge reads defined terms for its lanes
// outside.
struct RayTables {
    static constexpr int kSlack = 3;
    int width = 0, height = 0, strata = 1;
    glm::vec3 eye{0};
    float near = 0, far = 0;
    std::vector<float> columns[3]; // component c of the term at [offset * (width + kSlack) + x]
    std::vector<float> rows[3];    // component c of the term at [offset * (height + kSlack) + y]

    RayTables(const PixelCamera& camera, int strataPerAxis)
        : width(camera.width), height(camera.height), strata(strataPerAxis), eye(camera.eyeF),
          near(float(camera.near)), far(float(camera.far)) {
        const size_t cw = size_t(width + kSlack), ch = size_t(height + kSlack);
        for (int c = 0; c < 3; ++c) {
            columns[c].resize(size_t(strata + 1) * cw);
            rows[c].resize(size_t(strata + 1) * ch);
        }
        for (int i = 0; i <= strata; ++i) {
            float o = offset(i, strata);
            for (size_t x = 0; x < cw; ++x) {
                const glm::vec3 t(camera.columnTerm(float(x) + o));
                for (int c = 0; c < 3; ++c) columns[c][size_t(i) * cw + x] = t[c];
            }
            for (size_t y = 0; y < ch; ++y) {
                const glm::vec3 t(camera.rowTerm(float(y) + o));
                for (int c = 0; c < 3; ++c) rows[c][size_t(i) * ch + y] = t[c];
            }
        }
    }
    // The sub-pixel offset of stratum i of `strata` (i == strata: the centre).
    static float offset(int i, int strata) { return i == strata ? 0.5f : (float(i) + 0.5f) / float(strata); }
    // Component c of the column terms at offset i, from x = 0 (width + kSlack of them); of the rows.
    const float* column(int c, int i) const { return columns[c].data() + size_t(i) * size_t(width + kSlack); }
    const float* row(int c, int i) const { return rows[c].data() + size_t(i) * size_t(height + kSlack); }
    glm::vec3 columnTerm(int i, int x) const { return {column(0, i)[x], column(1, i)[x], column(2, i)[x]}; }
    glm::vec3 rowTerm(int j, int y) const { return {row(0, j)[y], row(1, j)[y], row(2, j)[y]}; }
    // The ray from a column and a row term (what a packet's set-up does per lane); tScale: the
    // length of the unnormalized direction (view depth z is t / tScale).
    core::Ray fromTerms(const glm::vec3& column, const glm::vec3& row) const {
        const glm::vec3 d = column + row;
        const float len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        core::Ray r;
        r.origin = eye;
        r.dir = d * (1.0f / len);
        r.tNear = near * len;
        r.tFar = far * len;
        return r;
    }
    // The ray through pixel (x, y) at stratum (si, sj).
    core::Ray ray(int x, int y, int si, int sj) const { return fromTerms(columnTerm(si, x), rowTerm(sj, y)); }
};

} // namespace rt
