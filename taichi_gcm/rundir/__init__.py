"""The run directory: what a run writes and how it is read back.

``formats`` declares the files (columns, units), ``writer`` writes them atomically, ``lock``
guards a directory against a second writer and the overwrite rule, ``paths`` checks an output
path before any work, ``checkpoint`` is the checkpoint file format, ``provenance`` the block
that says what made a run. No lab-test logic lives here: the runner above uses it.
"""
