"""Visual QA: rerun recordings and pictures."""
