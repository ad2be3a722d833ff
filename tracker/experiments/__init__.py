"""Experiments built on the library: the paper's single-scan Monte-Carlo (``paper/``) and the
multi-frame comparison of association strategies (``compare/``)."""
