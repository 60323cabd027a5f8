// Student bug 2: the specular term without the N.L > 0 test. Where the light is behind the
// surface, R.V can still be positive: highlights appear on the unlit side (specular gains energy
// where the reference has none). Compare with phong.glsl.
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c = Components(vec3(0.0), vec3(0.0), vec3(0.0), m.ke);
    for (int i = 0; i < lightCount(); ++i) {
        LightAt l = lightAt(i, P); // its direction L, factor (attenuation x spot) and colours
        c.diffuse += l.factor * (m.kd * l.diffuse * max(dot(N, l.L), 0.0));
        float s = specularLobe(dot(reflect(-l.L, N), V), m.shininess); // BUG: no N.L > 0 test
        c.specular += l.factor * (m.ks * l.specular * s);
        c.ambient += m.ka * l.ambient;
    }
    return c;
}
