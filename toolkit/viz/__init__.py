"""Output: meshcat scenes, matplotlib figures and the HTML report of what the core computes.

The core never imports this package (``tests/test_lint.py`` checks it); the CLI does.
"""
