"""A run's report: the HTML pages of optimizer runs (``report``) and of a commissioning."""
