namespace cmp { void placeholder() {} }
