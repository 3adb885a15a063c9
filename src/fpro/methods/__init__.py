"""Comparison methods of the paper's Section 5, one ``MethodFn`` each.

>>> from fpro.methods.registry import METHODS, get_method
>>> sorted(METHODS)  # doctest: +SKIP
['fpro', 'fpro-n', 'fpro-r', 'ppg', 'sac', 'td3']

The registry imports each method lazily, so importing this package is cheap.
"""
