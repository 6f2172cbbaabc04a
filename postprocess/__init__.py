"""hydrosph.postprocess"""
