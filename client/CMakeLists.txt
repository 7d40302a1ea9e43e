# The thin DDS clients (susp: inject, mode, status, record, dash, control) arrive with the
# client issue; they build on common/ and idl/ like the server.
