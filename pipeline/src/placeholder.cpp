namespace pipeline { void placeholder() {} }
