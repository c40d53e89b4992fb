# The two arms' fields, explicit (the scenario defaults are the second since session 28):
# for close_probe.py (its "section.field" form) and for --scenario-text.
P=docs/results/close_contact/close_probe.py
OFF_P="{controller.close_contact_tension: 0.0, controller.close_rate: 0.25}"
ON_P="{controller.close_contact_tension: 4.0, controller.close_rate: 0.1}"
OFF="{controller: {close_contact_tension: 0.0, close_rate: 0.25}}"
ON="{controller: {close_contact_tension: 4.0, close_rate: 0.1}}"
