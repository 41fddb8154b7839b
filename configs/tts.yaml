defaults:
  - common
  - _self_
text: ???             # what to say (mandatory), e.g. text="Hello there, how are you?"
out: speech.wav       # the WAV; word timings are written beside it with a .json suffix
voice: en-us          # an espeak-ng voice name (`espeak-ng --voices`)
rate_wpm: 135         # espeak's rate, words per minute without pauses (80..450): 135 speaks a transcript at about 160-168
pitch: 50             # base pitch, 0..100 (50 normal)
