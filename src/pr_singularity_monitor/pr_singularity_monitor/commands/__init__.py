"""Sub-commands of the command-line tool, one module each (add_arguments + run)."""
