"""Genesis of a specimen (SPEC section 4): specimen files, packing, the assembly and its
cache (docs/genesis.md); ``pipeline`` runs steps 1-5."""
