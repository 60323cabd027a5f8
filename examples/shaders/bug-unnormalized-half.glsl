// Student bug 1: the half vector is not normalized. |L + V| = 2 cos(angle(L, V) / 2) is above 1
// unless L and V are more than 120 degrees apart, so N.(L + V) exceeds 1 around the highlight and
// pow() inflates it: the specular layer gains energy (a negative specular loss) in and around the
// highlights. Compare with blinn-phong.glsl.
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c = Components(vec3(0.0), vec3(0.0), vec3(0.0), m.ke);
    for (int i = 0; i < lightCount(); ++i) {
        LightAt l = lightAt(i, P); // its direction L, factor (attenuation x spot) and colours
        c.diffuse += l.factor * (m.kd * l.diffuse * max(dot(N, l.L), 0.0));
        float s = dot(N, l.L) > 0.0 ? specularLobe(dot(N, l.L + V), m.shininess) : 0.0; // BUG: H = L + V
        c.specular += l.factor * (m.ks * l.specular * s);
        c.ambient += m.ka * l.ambient;
    }
    return c;
}
