// Ray-torus and ray-cylinder intersection in double precision (object space).
#include "rt/analytic.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rt {

namespace {

// p(x) = sum c[k] x^k, k = 0..deg, and its derivative, by Horner.
void evalPoly(const double* c, int deg, double x, double& value, double& slope) {
    value = c[deg];
    slope = 0;
    for (int k = deg - 1; k >= 0; --k) {
        slope = slope * x + value;
        value = value * x + c[k];
    }
}

double evalPoly(const double* c, int deg, double x) {
    double v, s;
    evalPoly(c, deg, x, v, s);
    return v;
}

// The root of p in [a, b], where p(a) and p(b) have opposite signs and p has no other root:
// Newton steps from the secant's point, replaced by bisection whenever one would leave the shrinking
// bracket, until a step or the bracket is below tol relative (1e-16: the last bits).
double bracketedRoot(const double* c, int deg, double a, double b, double pa, double pb, double tol) {
    const bool negAtA = pa < 0;
    double x = a - pa * (b - a) / (pb - pa); // inside [a, b]: pa and pb have opposite signs
    if (!(x > std::min(a, b) && x < std::max(a, b))) x = 0.5 * (a + b);
    for (int i = 0; i < 200; ++i) {
        double v, s;
        evalPoly(c, deg, x, v, s);
        if (v == 0) return x;
        if ((v < 0) == negAtA) a = x; // a keeps the sign of p(a), b the other
        else b = x;
        double lo = std::min(a, b), hi = std::max(a, b);
        double next = s != 0 ? x - v / s : lo - 1;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (std::abs(next - x) <= tol * (1 + std::abs(x)) || hi - lo <= tol * (1 + std::abs(x))) return next;
        x = next;
    }
    return x;
}

// The smallest root of p (degree deg) in [a, b] given p(a) and p(b) of opposite signs (or one of
// them 0), where p has at most one root; false when they have the same sign.
bool singleRoot(const double* c, int deg, double a, double b, double pa, double pb, double& root) {
    if (pa == 0) root = a;
    else if (pb == 0) root = b;
    else if ((pa < 0) != (pb < 0)) root = bracketedRoot(c, deg, a, b, pa, pb, 1e-16);
    else return false;
    return true;
}

// The roots of the quadratic c0 + c1 x + c2 x^2 inside (lo, hi), ascending, without the
// cancellation of the textbook formula.
int quadraticRootsInside(double c0, double c1, double c2, double lo, double hi, double* out) {
    double r[2];
    int n = 0;
    if (c2 == 0) {
        if (c1 != 0) r[n++] = -c0 / c1;
    } else {
        double disc = c1 * c1 - 4 * c2 * c0;
        if (disc >= 0) {
            double q = -0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
            r[n++] = q / c2;
            if (q != 0) r[n++] = c0 / q;
        }
    }
    if (n == 2 && r[0] > r[1]) std::swap(r[0], r[1]);
    int m = 0;
    for (int k = 0; k < n; ++k)
        if (r[k] > lo && r[k] < hi) out[m++] = r[k];
    return m;
}

// The smallest real root of the quartic f in [0, span], searched from the left. The roots of f''
// (a quadratic) split the interval into pieces where f' is monotone, so f is convex or concave on
// each and has at most two roots there: with f of opposite signs at a piece's ends it has exactly
// one, found at once; with the same sign, none or two, and the root of f' inside (the extremum,
// at most one) splits the piece into two where f is monotone. The search stops at the first root,
// so most pieces, and most extrema, are never looked at. A touching (double) root counts only where
// f reaches exactly 0.
bool firstQuarticRoot(const double f[5], double span, double& root) {
    const double f1[4] = {f[1], 2 * f[2], 3 * f[3], 4 * f[4]}; // f'
    double crit2[2];
    const int n2 = quadraticRootsInside(2 * f[2], 6 * f[3], 12 * f[4], 0, span, crit2);
    double a = 0, fa = evalPoly(f, 4, 0);
    for (int k = 0; k <= n2; ++k) {
        const double b = k < n2 ? crit2[k] : span;
        if (!(b > a)) continue;
        const double fb = evalPoly(f, 4, b);
        if (singleRoot(f, 4, a, b, fa, fb, root)) return true;
        // f has the same sign at both ends: a root only if the extremum inside crosses 0. The
        // extremum needs no more than 1e-10: f is flat there, off by ~f'' 1e-20.
        const double f1a = evalPoly(f1, 3, a), f1b = evalPoly(f1, 3, b);
        if (f1a != 0 && f1b != 0 && (f1a < 0) != (f1b < 0)) {
            const double c = bracketedRoot(f1, 3, a, b, f1a, f1b, 1e-10);
            if (c > a && c < b) {
                const double fc = evalPoly(f, 4, c);
                if (singleRoot(f, 4, a, c, fa, fc, root)) return true;
            }
        }
        a = b, fa = fb;
    }
    return false;
}

} // namespace

bool intersectTorus(double R, double r, const glm::dvec3& oIn, const glm::dvec3& dIn, double tNear, double tFar,
                    double& tHit) {
    const double len = glm::length(dIn);
    if (!(len > 0) || !std::isfinite(len)) return false;
    const glm::dvec3 d = dIn / len;
    // The bounding sphere of radius B = R + r: the quartic is solved only between its entry and
    // exit, with the origin moved to the entry and lengths in units of B, so every coefficient is
    // of order 1 however far the eye is (no cancellation from a distant origin).
    // The chord comes from the point of closest approach to the centre, not from b^2 - c: that
    // difference of two numbers of order |o|^2 lost the entry by ~1e-6 B for an eye 1e5 away, and a
    // ray entering the tube near the outer equator (where torus and sphere touch) then started
    // inside the tube and returned the exit: a hole. The chord is widened by a margin (f > 0
    // outside the torus, so starting early loses no root).
    const double B = R + r;
    const double tc = -glm::dot(oIn, d);
    const glm::dvec3 closest = oIn + tc * d;
    double disc = B * B - glm::dot(closest, closest);
    if (!(disc > 0)) return false;
    const double half = std::sqrt(disc), margin = 1e-9 * B + 1e-15 * std::abs(tc);
    double s0 = tc - half - margin, s1 = tc + half + margin;
    double lo = std::max(s0, tNear * len), hi = std::min(s1, tFar * len);
    // The slab |y| <= r holds the whole torus: the chord is cut to it too (widened alike), which
    // rejects most rays that miss at once and shortens the interval searched for the others.
    if (d.y != 0) {
        const double ya = (-r - oIn.y) / d.y, yb = (r - oIn.y) / d.y;
        const double slabMargin = 1e-9 * B + 1e-15 * std::max(std::abs(ya), std::abs(yb));
        lo = std::max(lo, std::min(ya, yb) - slabMargin);
        hi = std::min(hi, std::max(ya, yb) + slabMargin);
    } else if (std::abs(oIn.y) > r * (1 + 1e-9)) {
        return false;
    }
    if (!(lo <= hi)) return false;

    const glm::dvec3 o = (oIn + lo * d) / B;
    const double Rs = R / B, rs = r / B, span = (hi - lo) / B;
    const double k = glm::dot(o, o) + Rs * Rs - rs * rs, a = glm::dot(o, d);
    const double R2 = Rs * Rs;
    // (|p|^2 + R^2 - r^2)^2 - 4 R^2 (px^2 + pz^2) with p = o + u d, |d| = 1, as a polynomial in u.
    double f[5];
    f[4] = 1;
    f[3] = 4 * a;
    f[2] = 4 * a * a + 2 * k - 4 * R2 * (d.x * d.x + d.z * d.z);
    f[1] = 4 * a * k - 8 * R2 * (o.x * d.x + o.z * d.z);
    f[0] = k * k - 4 * R2 * (o.x * o.x + o.z * o.z);
    double root;
    if (!firstQuarticRoot(f, span, root)) return false;
    tHit = (lo + root * B) / len;
    return tHit >= tNear && tHit <= tFar;
}

glm::dvec3 torusNormal(double R, const glm::dvec3& p) {
    double rho = std::sqrt(p.x * p.x + p.z * p.z);
    glm::dvec3 centre = rho > 0 ? glm::dvec3(p.x, 0, p.z) * (R / rho) : glm::dvec3(R, 0, 0);
    return glm::normalize(p - centre);
}

bool intersectCylinder(double radius, double h, bool caps, const glm::dvec3& o, const glm::dvec3& d, double tNear,
                       double tFar, double& tHit, CylinderPart& part) {
    // A relative slack of 1e-12 on the rim (side: |y| <= h, caps: x^2 + z^2 <= r^2) makes the two
    // tests overlap by a sliver, so rounding cannot let a ray through the edge between them.
    constexpr double kSlack = 1e-12;
    double best = std::numeric_limits<double>::infinity();
    auto consider = [&](double t, CylinderPart p) {
        if (t >= tNear && t <= tFar && t < best) {
            best = t;
            part = p;
        }
    };
    double a = d.x * d.x + d.z * d.z;
    if (a > 0) {
        double b = o.x * d.x + o.z * d.z, c = o.x * o.x + o.z * o.z - radius * radius;
        double disc = b * b - a * c;
        if (disc >= 0) {
            double q = -(b + std::copysign(std::sqrt(disc), b));
            double roots[2] = {q / a, q != 0 ? c / q : q / a};
            for (double t : roots)
                if (std::abs(o.y + t * d.y) <= h * (1 + kSlack)) consider(t, CylinderPart::Side);
        }
    }
    if (caps && d.y != 0) {
        for (int side : {1, -1}) {
            double t = (side * h - o.y) / d.y;
            double x = o.x + t * d.x, z = o.z + t * d.z;
            if (x * x + z * z <= radius * radius * (1 + kSlack))
                consider(t, side > 0 ? CylinderPart::Top : CylinderPart::Bottom);
        }
    }
    if (!std::isfinite(best)) return false;
    tHit = best;
    return true;
}

glm::dvec3 cylinderNormal(CylinderPart part, const glm::dvec3& p) {
    if (part == CylinderPart::Top) return {0, 1, 0};
    if (part == CylinderPart::Bottom) return {0, -1, 0};
    double rho = std::sqrt(p.x * p.x + p.z * p.z);
    return rho > 0 ? glm::dvec3(p.x / rho, 0, p.z / rho) : glm::dvec3(1, 0, 0);
}

} // namespace rt
