"""The engine: particles, bonds and their laws, walls, contacts, the step kernels and the
solver (Builder -> Model -> State -> Solver; docs/engine.md)."""
