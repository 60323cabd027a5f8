// A renderer that is not shadediff's: it reads only what shadediff hands over — `shadediff info
// SCENE --json` and the OBJ of `shadediff export` — and ray-casts the triangles on the CPU by the
// conventions of docs/shading-model.md ("Camera and pixels", "The model"). It links none of our
// libraries (only nlohmann/json, to read the JSON), and writes a float PFM that `shadediff
// compare` reads. The proof that the hand-over suffices (docs/external.md).
//
//   external_renderer SCENE-INFO.json SCENE.obj OUT.pfm
//
// Limits (an error, never a silent difference): no textures; per-pixel Phong shading of the
// interpolated vertex normals (shadediff's `phong` mode), one sample at each pixel centre.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

struct V3 {
    double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
V3 operator*(V3 a, V3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double length(V3 a) { return std::sqrt(dot(a, a)); }
V3 normalize(V3 a) { return (1.0 / length(a)) * a; }
V3 vec(const nlohmann::json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

struct Material {
    V3 ka, kd, ks, ke;
    double shininess = 0;
};
struct Light {
    std::string type;
    V3 color, position, direction, diffuse, specular, attenuation;
    double cosInner = 1, cosOuter = 1, exponent = 0;
};
struct Triangle {
    std::array<int, 3> v, n;
    int material = 0;
};
struct Mesh {
    std::vector<V3> v, n;
    std::vector<Triangle> tris;
};

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

// The OBJ as `shadediff export` writes it: v, vn, `usemtl mN` (N = index into the JSON's
// materials) and triangles `f a/a/a b/b/b c/c/c`.
Mesh readObj(const std::string& file) {
    std::ifstream in(file);
    if (!in) fail(file + ": cannot open");
    Mesh m;
    int material = 0;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ss(line);
        std::string key;
        ss >> key;
        if (key == "v" || key == "vn") {
            V3 p;
            ss >> p.x >> p.y >> p.z;
            (key == "v" ? m.v : m.n).push_back(p);
        } else if (key == "usemtl") {
            std::string name;
            ss >> name;
            if (name.size() < 2 || name[0] != 'm') fail(file + ": usemtl " + name + ": not an exported material");
            material = std::stoi(name.substr(1));
        } else if (key == "f") {
            Triangle t;
            t.material = material;
            for (int k = 0; k < 3; ++k) {
                std::string c;
                ss >> c;
                int vi = 0, ti = 0, ni = 0;
                if (std::sscanf(c.c_str(), "%d/%d/%d", &vi, &ti, &ni) != 3) fail(file + ": face corner " + c);
                t.v[size_t(k)] = vi - 1;
                t.n[size_t(k)] = ni - 1;
            }
            m.tris.push_back(t);
        }
    }
    return m;
}

// docs/shading-model.md, "The model": the cone factor given c = dot(-L, D).
double spotFactor(const Light& l, double c) {
    if (c < l.cosOuter) return 0;
    double s = c >= l.cosInner ? 1.0 : (c - l.cosOuter) / (l.cosInner - l.cosOuter);
    if (l.exponent > 0) s *= std::pow(c, l.exponent);
    return s;
}

V3 shade(const std::vector<Light>& lights, bool blinn, const Material& m, V3 P, V3 N, V3 V) {
    V3 total = m.ke;
    for (const Light& l : lights) {
        if (l.type == "ambient") {
            total = total + m.ka * l.color;
            continue;
        }
        V3 L;
        double factor = 1;
        if (l.type == "distant") {
            L = -l.direction;
        } else {
            V3 d = l.position - P;
            double dist = length(d);
            L = dist > 0 ? (1.0 / dist) * d : V3{};
            factor = 1.0 / (l.attenuation.x + l.attenuation.y * dist + l.attenuation.z * dist * dist);
            if (l.type == "spot") factor *= spotFactor(l, dot(-L, l.direction));
        }
        if (factor == 0) continue;
        double ndl = dot(N, L);
        V3 diffuse = std::max(ndl, 0.0) * (m.kd * l.diffuse);
        double base = blinn ? dot(N, normalize(L + V)) : dot(2 * ndl * N - L, V);
        double s = (ndl > 0 && base > 0) ? (m.shininess == 0 ? 1.0 : std::pow(base, m.shininess)) : 0.0;
        total = total + factor * (diffuse + s * (m.ks * l.specular));
    }
    return total;
}

} // namespace

int main(int argc, char** argv) try {
    if (argc != 4) {
        std::fprintf(stderr, "usage: external_renderer SCENE-INFO.json SCENE.obj OUT.pfm\n");
        return 2;
    }
    std::ifstream jin(argv[1]);
    if (!jin) fail(std::string(argv[1]) + ": cannot open");
    const nlohmann::json info = nlohmann::json::parse(jin);
    if (info.at("format") != "shadediff-scene-info" || info.at("version") != 1)
        fail(std::string(argv[1]) + ": not shadediff's scene info, version 1");
    const Mesh mesh = readObj(argv[2]);
    const int W = info.at("image").at("width"), H = info.at("image").at("height");
    const V3 background = vec(info.at("image").at("background"));
    const auto& cam = info.at("camera");
    const V3 eye = vec(cam.at("eye"));
    const double near = cam.at("near"), far = cam.at("far");
    // The ray through a pixel centre from the view basis and the projection's two scale factors
    // (docs/shading-model.md: P[0][0] = 1 / (aspect tan), P[1][1] = 1 / tan; V's rows s, u, -f).
    const auto& view = cam.at("view_from_world"); // column-major: element 4 c + r
    const auto& proj = cam.at("clip_from_view");
    const V3 s{view[0], view[4], view[8]}, u{view[1], view[5], view[9]}, f{-double(view[2]), -double(view[6]), -double(view[10])};
    const double sx = 1.0 / double(proj[0]), sy = 1.0 / double(proj[5]);
    std::vector<Material> materials;
    for (const auto& m : info.at("materials")) {
        if (!m.at("texture").is_null()) fail(std::string(argv[1]) + ": textures are not supported by this example");
        materials.push_back({vec(m.at("ambient")), vec(m.at("diffuse")), vec(m.at("specular")), vec(m.at("emission")),
                             m.at("shininess").get<double>()});
    }
    std::vector<Light> lights;
    for (const auto& j : info.at("lights")) {
        Light l;
        l.type = j.at("type");
        if (l.type == "ambient") l.color = vec(j.at("color"));
        else {
            l.diffuse = vec(j.at("diffuse"));
            l.specular = vec(j.at("specular"));
        }
        if (j.contains("position")) l.position = vec(j.at("position"));
        if (j.contains("direction")) l.direction = vec(j.at("direction"));
        if (j.contains("attenuation")) l.attenuation = vec(j.at("attenuation"));
        if (l.type == "spot") {
            l.cosInner = j.at("cos_inner");
            l.cosOuter = j.at("cos_outer");
            l.exponent = j.at("exponent");
        }
        lights.push_back(l);
    }
    const bool blinn = info.at("shading").at("specular_model") == "blinn-phong";
    const bool twoSided = info.at("shading").at("two_sided");

    std::vector<float> rgb(size_t(W) * size_t(H) * 3);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double ndcX = 2.0 * (x + 0.5) / W - 1.0, ndcY = 1.0 - 2.0 * (y + 0.5) / H;
            const V3 d = f + (ndcX * sx) * s + (ndcY * sy) * u; // view depth 1 per unit of t
            double best = far * (1 + 1e-7);
            const Triangle* hit = nullptr;
            double hb1 = 0, hb2 = 0;
            for (const Triangle& t : mesh.tris) { // Moller-Trumbore, double precision
                const V3 p0 = mesh.v[size_t(t.v[0])], e1 = mesh.v[size_t(t.v[1])] - p0, e2 = mesh.v[size_t(t.v[2])] - p0;
                const V3 pv = cross(d, e2);
                const double det = dot(e1, pv);
                if (std::fabs(det) < 1e-300) continue;
                const V3 tv = eye - p0;
                const double b1 = dot(tv, pv) / det;
                if (b1 < 0 || b1 > 1) continue;
                const V3 qv = cross(tv, e1);
                const double b2 = dot(d, qv) / det;
                if (b2 < 0 || b1 + b2 > 1) continue;
                const double depth = dot(e2, qv) / det; // t along d = view depth
                if (depth < near * (1 - 1e-7) || depth >= best) continue;
                best = depth;
                hit = &t;
                hb1 = b1;
                hb2 = b2;
            }
            V3 c = background;
            if (hit) {
                const double b0 = 1 - hb1 - hb2;
                const V3 p0 = mesh.v[size_t(hit->v[0])], p1 = mesh.v[size_t(hit->v[1])], p2 = mesh.v[size_t(hit->v[2])];
                const V3 P = b0 * p0 + hb1 * p1 + hb2 * p2;
                V3 N = normalize(b0 * mesh.n[size_t(hit->n[0])] + hb1 * mesh.n[size_t(hit->n[1])] + hb2 * mesh.n[size_t(hit->n[2])]);
                const V3 Vv = normalize(eye - P);
                if (twoSided && dot(cross(p1 - p0, p2 - p0), Vv) < 0) N = -N;
                if (size_t(hit->material) >= materials.size()) fail(std::string(argv[2]) + ": material index out of range");
                c = shade(lights, blinn, materials[size_t(hit->material)], P, N, Vv);
            }
            // PFM stores rows bottom first.
            float* out = &rgb[(size_t(H - 1 - y) * size_t(W) + size_t(x)) * 3];
            out[0] = float(c.x);
            out[1] = float(c.y);
            out[2] = float(c.z);
        }
    std::FILE* o = std::fopen(argv[3], "wb");
    if (!o) fail(std::string(argv[3]) + ": cannot write");
    std::fprintf(o, "PF\n%d %d\n-1.0\n", W, H);
    const bool ok = std::fwrite(rgb.data(), sizeof(float), rgb.size(), o) == rgb.size();
    if (std::fclose(o) != 0 || !ok) fail(std::string(argv[3]) + ": write failed");
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "external_renderer: error: %s\n", e.what());
    return 2;
}
