// Student bug 2: the specular term without the N.L > 0 test. Where the light is behind the
// surface, R.V can still be positive: highlights appear on the unlit side (specular gains energy
// where the reference has none). Compare with phong.glsl.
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
        float s = base > 0.0 ? pow(base, m.shininess) : 0.0; // BUG: no nDotL > 0 test
        c.diffuse += factor * (m.kd * l.diffuse * max(nDotL, 0.0));
        c.specular += factor * (m.ks * l.specular * s);
    }
    return c;
}
