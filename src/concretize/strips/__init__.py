"""PDDL and models: lifted typed-STRIPS models, PDDL in and out with the checks the `pddl`
package lacks, and IPC plan files.
"""
