"""The sagittal 1 kHz control step as one CasADi ``Function`` (``step_function``), the same
step made of the Python loop's parts (``python_step``) it is verified against, its recorded
input logs (``log``), and its C package (``c_package``, built and loaded by ``build``)."""
