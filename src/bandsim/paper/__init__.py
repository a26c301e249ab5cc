"""The paper's runs as bandsim measures them: the claims of Taberlet, Losert & Richard (2004) against
the run files (``reproduction``: runs B and C), the oscillation experiments (``experiments``), the
seeds (``seeds``), the thin-slice test of the friction law (``explicit_slice``), and the docs'
tables rendered from the kept records (``docs``). Everything reads run files through
bandsim.analysis, at the analysis level: nothing here simulates.
"""

# the reproductions bandsim.paper.make makes (a study's ``paper:`` key)
KINDS = ("claims", "experiments", "seeds", "slice", "core")
