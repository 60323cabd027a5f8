// rt::intersectTorus over 16 rays at once, in double vectors of the CPU's width (4 lanes at a time
// with AVX2, 2 otherwise; vec::runLanes picks the build, packet_lanes.h says why): the scalar
// function's operations lane for lane, in its order (built without FMA contraction), so each lane's
// answer is the scalar one bit for bit at every width; the lanes step together, a finished lane is
// masked off, and a chunk without an active lane is skipped.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "rt/analytic.h"
#include "packet_lanes.h"

namespace rt {

namespace {

// The torus over N rays at once (N doubles: half the float lanes of the width the CPU runs).
template <int N>
struct Torus {
    static constexpr int kN = N;
    using D = typename vec::VectorOf<double, N>::type;
    using M = typename vec::VectorOf<int64_t, N>::type; // -1 (true) or 0 per lane
    static_assert(sizeof(D) == N * sizeof(double) && sizeof(M) == N * sizeof(int64_t));

    [[gnu::always_inline]] static D splat(double s) { return D{} + s; }
    [[gnu::always_inline]] static bool any(M m) {
        int64_t r = 0;
        for (int i = 0; i < kN; ++i) r |= m[i];
        return r != 0;
    }
    [[gnu::always_inline]] static D sel(M m, D a, D b) { return m ? a : b; }
    [[gnu::always_inline]] static D vmax(D a, D b) { return a < b ? b : a; } // std::max's choice
    [[gnu::always_inline]] static D vmin(D a, D b) { return b < a ? b : a; } // std::min's choice
    [[gnu::always_inline]] static D vabs(D a) { return a < 0 ? -a : a; }
    [[gnu::always_inline]] static D vsqrt(D v) {
        D r;
        for (int i = 0; i < kN; ++i) r[i] = std::sqrt(v[i]);
        return r;
    }
    [[gnu::always_inline]] static D copysignv(D mag, D sgn) {
        D r;
        for (int i = 0; i < kN; ++i) r[i] = std::copysign(mag[i], sgn[i]);
        return r;
    }

    struct Quartic {
        D c[5]; // f = sum c[k] u^k, c[4] = 1
    };

    // f and f' at x (evalPoly's Horner, degree 4).
    [[gnu::always_inline]] static void eval4(const Quartic& f, D x, D& v, D& s) {
        v = f.c[4];
        s = D{};
        for (int k = 3; k >= 0; --k) {
            s = s * x + v;
            v = v * x + f.c[k];
        }
    }
    [[gnu::always_inline]] static D value4(const Quartic& f, D x) {
        D v, s;
        eval4(f, x, v, s);
        return v;
    }
    // f' (coefficients f1[0..3]) and f'' at x.
    [[gnu::always_inline]] static void eval3(const D* f1, D x, D& v, D& s) {
        v = f1[3];
        s = D{};
        for (int k = 2; k >= 0; --k) {
            s = s * x + v;
            v = v * x + f1[k];
        }
    }

    // bracketedRoot on the lanes of `todo`: f (deg 4) or f' (deg 3) with the bracket [a, b], p(a) = pa
    // and p(b) = pb of opposite signs; the lanes iterate together, each stopping where the scalar
    // loop would. Returns the roots (lanes outside `todo`: 0).
    // Inlined into the caller, so that it is built for the caller's instruction set.
    template <int Deg>
    [[gnu::always_inline]] static D bracketedRoots(const Quartic& f, const D* f1, M todo, D a, D b, D pa, D pb, double tol) {
        auto evalP = [&](D x, D& v, D& s) {
            if constexpr (Deg == 4) eval4(f, x, v, s);
            else eval3(f1, x, v, s);
        };
        const M negAtA = pa < 0;
        const D safeDen = sel(todo, pb - pa, splat(1));
        D x = a - pa * (b - a) / safeDen;
        x = sel((x > vmin(a, b)) & (x < vmax(a, b)), x, 0.5 * (a + b));
        D out{};
        M live = todo;
        for (int i = 0; i < 200 && any(live); ++i) {
            D v, s;
            evalP(x, v, s);
            const M zero = live & (v == 0);
            out = sel(zero, x, out);
            live = live & ~zero;
            const M keepA = ~((v < 0) ^ negAtA);
            a = sel(live & keepA, x, a);
            b = sel(live & ~keepA, x, b);
            const D lo = vmin(a, b), hi = vmax(a, b);
            D next = sel(s != 0, x - v / sel(s != 0, s, splat(1)), lo - 1);
            next = sel((next > lo) & (next < hi), next, 0.5 * (lo + hi));
            const D scale = tol * (1 + vabs(x));
            const M done = live & ((vabs(next - x) <= scale) | (hi - lo <= scale));
            out = sel(done, next, out);
            live = live & ~done;
            x = sel(live, next, x);
        }
        return sel(live, x, out); // the scalar loop's last x after 200 steps
    }

    // Lanes j0 .. j0 + N - 1 of intersectTorus16.
    [[gnu::always_inline]] static void lanes(double R, double r, const TorusRays16& rays, int j0, int32_t* hit,
                                                       double* tHit) {
        M valid;
        for (int i = 0; i < kN; ++i) valid[i] = rays.active[j0 + i] ? -1 : 0;
        if (!any(valid)) {
            for (int i = 0; i < kN; ++i) hit[j0 + i] = 0, tHit[j0 + i] = 0.0;
            return;
        }
        D ox, oy, oz, dx, dy, dz, tNear, tFar;
        std::memcpy(&ox, rays.ox + j0, sizeof ox);
        std::memcpy(&oy, rays.oy + j0, sizeof oy);
        std::memcpy(&oz, rays.oz + j0, sizeof oz);
        std::memcpy(&dx, rays.dx + j0, sizeof dx);
        std::memcpy(&dy, rays.dy + j0, sizeof dy);
        std::memcpy(&dz, rays.dz + j0, sizeof dz);
        std::memcpy(&tNear, rays.tNear + j0, sizeof tNear);
        std::memcpy(&tFar, rays.tFar + j0, sizeof tFar);

        const D len = vsqrt(dx * dx + dy * dy + dz * dz);
        valid = valid & (len > 0) & (len - len == 0); // finite and positive
        const D lenSafe = sel(valid, len, splat(1));
        const D ux = dx / lenSafe, uy = dy / lenSafe, uz = dz / lenSafe;
        const double B = R + r;
        const D tc = -(ox * ux + oy * uy + oz * uz);
        const D cx = ox + tc * ux, cy = oy + tc * uy, cz = oz + tc * uz;
        const D disc = B * B - (cx * cx + cy * cy + cz * cz);
        valid = valid & (disc > 0);
        const D half = vsqrt(sel(valid, disc, D{})), margin = 1e-9 * B + 1e-15 * vabs(tc);
        const D s0 = tc - half - margin, s1 = tc + half + margin;
        D lo = vmax(s0, tNear * len), hi = vmin(s1, tFar * len);
        const M slanted = uy != 0;
        const D uySafe = sel(slanted, uy, splat(1));
        const D ya = (-r - oy) / uySafe, yb = (r - oy) / uySafe;
        const D slabMargin = 1e-9 * B + 1e-15 * vmax(vabs(ya), vabs(yb));
        lo = sel(slanted, vmax(lo, vmin(ya, yb) - slabMargin), lo);
        hi = sel(slanted, vmin(hi, vmax(ya, yb) + slabMargin), hi);
        valid = valid & (slanted | ~(vabs(oy) > r * (1 + 1e-9)));
        valid = valid & (lo <= hi);

        Quartic f;
        const D qx = (ox + lo * ux) / B, qy = (oy + lo * uy) / B, qz = (oz + lo * uz) / B;
        const double Rs = R / B, rs = r / B;
        const D span = (hi - lo) / B;
        const D k = (qx * qx + qy * qy + qz * qz) + Rs * Rs - rs * rs, a = qx * ux + qy * uy + qz * uz;
        const double R2 = Rs * Rs;
        f.c[4] = splat(1);
        f.c[3] = 4 * a;
        f.c[2] = 4 * a * a + 2 * k - 4 * R2 * (ux * ux + uz * uz);
        f.c[1] = 4 * a * k - 8 * R2 * (qx * ux + qz * uz);
        f.c[0] = k * k - 4 * R2 * (qx * qx + qz * qz);
        const D f1[4] = {f.c[1], 2 * f.c[2], 3 * f.c[3], 4 * f.c[4]};

        // The roots of f'' (quadraticRootsInside with c2 = 12 f[4] = 12, never 0) inside (0, span),
        // ascending: the pieces' ends p[0] = 0 < p[1] <= p[2] <= p[3] = span (a missing root: span).
        const D c0 = 2 * f.c[2], c1 = 6 * f.c[3], c2 = 12 * f.c[4];
        const D qd = c1 * c1 - 4 * c2 * c0;
        const M real = qd >= 0;
        const D q = -0.5 * (c1 + copysignv(vsqrt(sel(real, qd, D{})), c1));
        D r0 = q / c2, r1 = c0 / sel(q != 0, q, splat(1));
        const M has0 = real, has1 = real & (q != 0);
        const M swap = has1 & (r0 > r1);
        const D lowR = sel(swap, r1, r0), highR = sel(swap, r0, r1);
        const M in0 = has0 & (lowR > 0) & (lowR < span), in1 = has1 & (highR > 0) & (highR < span);
        // out[] keeps the inside roots in order: the first inside one, then the second.
        const D p1 = sel(in0, lowR, sel(in1, highR, span));
        const D p2 = sel(in0 & in1, highR, span);
        const D ends[4] = {D{}, p1, p2, span};

        M searching = valid, bracketed = M{}, found = M{};
        D root{}, ba{}, bb{}, bfa{}, bfb{}; // the bracket [ba, bb] of the lanes whose root is still to find
        D pa = ends[0], fpa = value4(f, ends[0]);
        // singleRoot on the lanes of `m`: an end at 0 is the root; opposite signs give a bracket.
        auto single = [&](M m, D x0, D x1, D v0, D v1) {
            const M at0 = m & (v0 == 0), at1 = m & ~at0 & (v1 == 0);
            const M cross = m & ~at0 & ~at1 & ((v0 < 0) ^ (v1 < 0));
            root = sel(at0, x0, sel(at1, x1, root));
            found = found | at0 | at1;
            ba = sel(cross, x0, ba), bb = sel(cross, x1, bb), bfa = sel(cross, v0, bfa), bfb = sel(cross, v1, bfb);
            bracketed = bracketed | cross;
            searching = searching & ~(at0 | at1 | cross);
        };
        for (int piece = 0; piece < 3 && any(searching); ++piece) {
            const D pb = ends[piece + 1];
            const M open = searching & (pb > pa); // the scalar loop skips an empty piece
            const D fpb = value4(f, pb);
            single(open, pa, pb, fpa, fpb);
            const M rest = open & searching; // f has the same sign at both ends
            D f1a, f1b, dummy;
            eval3(f1, pa, f1a, dummy);
            eval3(f1, pb, f1b, dummy);
            const M extremum = rest & (f1a != 0) & (f1b != 0) & ((f1a < 0) ^ (f1b < 0));
            if (any(extremum)) {
                const D c = bracketedRoots<3>(f, f1, extremum, pa, pb, f1a, f1b, 1e-10);
                const M inside = extremum & (c > pa) & (c < pb);
                single(inside, pa, c, fpa, value4(f, c));
            }
            pa = sel(open, pb, pa);
            fpa = sel(open, fpb, fpa);
        }
        if (any(bracketed)) root = sel(bracketed, bracketedRoots<4>(f, f1, bracketed, ba, bb, bfa, bfb, 1e-16), root);
        found = found | bracketed;
        const D t = (lo + root * B) / lenSafe;
        const M hits = valid & found & (t >= tNear) & (t <= tFar);
        for (int i = 0; i < kN; ++i) {
            hit[j0 + i] = hits[i] ? -1 : 0;
            tHit[j0 + i] = hits[i] ? t[i] : 0.0;
        }
    }
};

// intersectTorus16 over the packet's lanes from lane o, for vec::runLanes: Width float lanes at a
// time, as two chunks of Width / 2 doubles.
template <int Width>
struct TorusLanes : vec::Lanes<Width> {
    [[gnu::always_inline]] void operator()(double R, double r, const TorusRays16& rays, int32_t* hit,
                                           double* tHit) const {
        Torus<Width / 2>::lanes(R, r, rays, this->o, hit, tHit);
        Torus<Width / 2>::lanes(R, r, rays, this->o + Width / 2, hit, tHit);
    }
};

} // namespace

void intersectTorus16(double R, double r, const TorusRays16& rays, int32_t* hit, double* tHit) {
    vec::runLanes<TorusLanes>(R, r, rays, hit, tHit);
}

} // namespace rt
