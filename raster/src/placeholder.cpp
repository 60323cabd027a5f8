namespace gl { void placeholder() {} }
