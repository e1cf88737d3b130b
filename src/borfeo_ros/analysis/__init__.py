"""ROS-free, offline analysis of borfeo runs (pandas, matplotlib; no run-time module imports it).

* ``reports/``: a run's report (``report`` and its pieces) and a commissioning's report page.
* ``studies/``: rating studies (stimulus export, questionnaire design, jsPsych, the ratings'
  statistics and plots, synthetic studies), the machine rating and the model fitted to people.
* here, what both use: ``run_folders`` (reading run folders), ``face_crop`` (faces cropped alike)
  and ``palette`` (one colour per emotion). A report never imports a study.
"""
