"""Acoustic environment around the capsule: HRIR spatialisation, office room, noises.

Submodules are imported explicitly (``nico_shake_env.audio.binaural`` etc.) so that importing the
package stays cheap.
"""
