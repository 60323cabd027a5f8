// A correct Phong (docs/shading-model.md, "The model", with R = 2 (N.L) N - L): agrees with
// shadediff's own lighting on a scene with "specular_model": "phong" (the default).
//   shadediff diff scenes/default.json --out out --shader mine=examples/shaders/phong.glsl
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c;
    c.ambient = vec3(0.0);
    c.diffuse = vec3(0.0);
    c.specular = vec3(0.0);
    c.emission = m.ke;
    for (int i = 0; i < lightCount(); ++i) {
        Light l = sceneLight(i);
        if (l.type == kAmbientLight) {
            c.ambient += m.ka * l.diffuse;
            continue;
        }
        vec3 L;
        float factor = 1.0;
        if (l.type == kDistantLight) {
            L = -l.direction;
        } else {
            vec3 d = l.position - P;
            float dist = length(d);
            L = dist > 0.0 ? d / dist : vec3(0.0);
            factor = 1.0 / (l.attenuation.x + l.attenuation.y * dist + l.attenuation.z * dist * dist);
            if (l.type == kSpotLight) factor *= spotFactor(dot(-L, l.direction), l.cosInner, l.cosOuter, l.exponent);
        }
        float nDotL = dot(N, L);
        vec3 R = 2.0 * nDotL * N - L;
        float base = dot(R, V);
        float s = (nDotL > 0.0 && base > 0.0) ? pow(base, m.shininess) : 0.0;
        c.diffuse += factor * (m.kd * l.diffuse * max(nDotL, 0.0));
        c.specular += factor * (m.ks * l.specular * s);
    }
    return c;
}
