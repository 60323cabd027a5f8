// A user shader missing the semicolon at the end of line 4 (GLSL reports it at line 5), for the bad-input suite.
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c;
    c.ambient = vec3(0.0)
    return c;
}
