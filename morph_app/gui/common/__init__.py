"""What every mode shares: look and feel, dialogs, jobs, solver processes, small widgets."""
