# Builds every network in this folder from its plain-XML sources with netconvert.
# (filled in by the network work)
add_custom_target(intman_networks ALL)
