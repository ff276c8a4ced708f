"""Layer 6, applications of the library.

The paper's study, scenarios, comparison, robustness, benchmarks and studies at scale. Submodules
are imported on use (``from nasmc.studies import paper``).
"""
