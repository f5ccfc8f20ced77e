// Shadows the real header in tests/install: a public transgesture header must not need it.
#error public header must not include this
