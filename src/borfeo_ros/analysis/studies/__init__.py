"""Rating studies: stimuli from runs, the questionnaire, the ratings' statistics, machine rating, the human model."""
