"""The command line's commands, one module per group, imported only when their command runs.

:mod:`crabster_plan.cli` parses the arguments and runs the function its subcommand names (module and function as
text), so ``crabster-plan torque`` never imports the planner, the posture studies or the benchmarks: a command
pays only for what it uses. Each ``cmd_*`` takes the parsed arguments and returns the exit code.
"""
