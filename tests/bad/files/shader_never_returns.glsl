Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
  Components c; c.ambient=vec3(0); c.diffuse=vec3(0); c.specular=vec3(0); c.emission=vec3(0);
  float s = 0.0; for (int i = 0; i >= 0; i += 0) { s += 1.0; }
 c.ambient = vec3(s);  return c;
}
