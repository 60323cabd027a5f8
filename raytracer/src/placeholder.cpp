namespace rt { void placeholder() {} }
