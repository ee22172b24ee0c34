"""Named specimens and the paper's parameter sets (TOML data, no code).

The folder sits at the repository's top level (design card) and is installed as the data
package ``taichi_gcm.specimens``; read it through :mod:`taichi_gcm.genesis.specimen`.
"""
